name: exp3_wall_with_dsm
description: >
  Static wall with its DSM term (paper Sec. V-D1, Figs. 8-9): the same wall and steps as
  Exp. 2, now with Delta^w in the DSM. qB at 3.5 s puts the hand behind the wall; the robot
  must stop in front of it. As in the paper the end-effector speed DSM is off.
include: ../configs/erg_paper.yaml
duration: 6.5         # s
erg:
  ee_velocity: {enabled: false}
reference:
  joint_steps:
    - {t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}    # qA
    - {t: 3.5, q: [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}    # qB, behind the wall
obstacles:
  walls:
    - {name: wall, normal_deg: 310, d: 0.55, delta: 0.01, zeta: 0.25, kappa: 100, dsm: true}
expect:
  # The paper: the wall is never violated. Here too, and the hand settles in front of it.
  max_violation:
    wall: 0.0005              # m
    torque: 0.0               # Nm
    joint_position: 0.0       # rad
    joint_velocity: 0.0       # rad/s
  min_clearance: {wall: {min: 0.0}}          # m, segment model
  min_mesh_clearance: {wall: {min: 0.0}}     # m, PyBullet collision meshes
  final_clearance: {wall: {min: 0.01}}       # m: at rest in front of the wall, beyond delta
  final_error:
    qr_qv: {min: 0.3}         # rad: qB is inadmissible, never reached
    qv_q: 0.05                # rad: q_v has stood still since ~5 s and q is within 0.021 rad of it
  min_dsm: 0.0
  status: completed
