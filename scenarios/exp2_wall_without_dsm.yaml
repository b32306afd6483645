name: exp2_wall_without_dsm
description: >
  Static wall without its DSM term (paper Sec. V-D1, Figs. 6-7): wall normal at 310 deg about z,
  d = 0.55 m, delta 0.01 m, zeta 0.25 m, kappa 100; the wall acts through the navigation field
  only. qB at 3.5 s puts the hand behind the wall (steady-state inadmissible). As in the paper
  the end-effector speed DSM is off.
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
    - {name: wall, normal_deg: 310, d: 0.55, delta: 0.01, zeta: 0.25, kappa: 100, dsm: false}
expect:
  # The paper saw the wall violated by almost 2 cm near t = 4.3 s on the real robot. In this
  # simulation (perfect model) the repulsion alone keeps the joint segments ~6 cm in front of
  # the wall and the link shells ~8 mm (docs/experiments.md, results table). The bounds state what we measure.
  max_violation:
    wall: 0.0                 # m
    torque: 0.0               # Nm
    joint_position: 0.0       # rad
    joint_velocity: 0.0       # rad/s
    # The paper left the end-effector speed DSM out as "not violated in both experiments";
    # here, without it, the hand exceeds Franka's 1.7 m/s by ~0.4 m/s after the qB step.
    ee_linear_velocity: {min: 0.2, max: 0.6}     # m/s
  min_clearance: {wall: {min: 0.05, max: 0.075}}       # m, segment model
  min_mesh_clearance: {wall: {min: 0.0, max: 0.02}}    # m, PyBullet collision meshes
  final_error: {qr_qv: {min: 0.3}}   # rad: qB is inadmissible, q_v stops in front of the wall
  status: completed
