name: exp1_obstacle_free
description: >
  Obstacle-free environment (paper Sec. V-C, Figs. 4-5): steps to qA at 0.5 s, qB at 3.5 s and
  back to q0 at 6.5 s, with the torque, joint range, joint speed, end-effector speed and
  terminal energy constraints (kappa 9, 115, 70, 70, 7.5).
include: [../configs/erg_paper.yaml, ../configs/exp1_reference.yaml]
duration: 10.0        # s
seed: 0
expect:
  # The paper's claims: no constraint violated at any instant, Delta >= 0, the references reached.
  max_violation:
    torque: 0.0                 # Nm
    joint_position: 0.0         # rad
    joint_velocity: 0.0         # rad/s
    ee_linear_velocity: 0.0     # m/s
    ee_angular_velocity: 0.0    # rad/s
  reflexes: none
  min_dsm: 0.0
  final_error: {qr_q: 0.02}     # rad, |q_r - q| at the end
  status: completed
