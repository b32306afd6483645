name: exp1_without_erg
description: >
  Exp. 1's steps fed straight to PD+g (no ERG): the paper's reason for the ERG (Sec. V-C,
  "the robot will stop immediately due to an effort or velocity constraint violation").
include: [../configs/erg_paper.yaml, ../configs/exp1_reference.yaml]
duration: 10.0        # s
erg: {enabled: false}
expect:
  reflexes: {any_of: [torque, joint_velocity]}   # Franka's controller would stop the robot
  max_violation: {torque: {min: 1.0}}            # Nm: the raw step saturates the drives
  status: completed
