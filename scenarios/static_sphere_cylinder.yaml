name: static_sphere_cylinder
description: >
  Exp. 1's steps with a static sphere and a static cylinder across the path of the end effector
  (the paper guarantees static obstacles): a ball (r 0.06 m) on the way from qA to qB, a post
  (r 0.04 m) on the way from q0 to qA; both targets stay admissible. delta 0.01, zeta 0.40, kappa 150.
include: [../configs/erg_paper.yaml, ../configs/exp1_reference.yaml]
duration: 10.0        # s
obstacles:
  spheres:
    - {name: ball, center: [0.62, 0.0, 0.38], radius: 0.06, delta: 0.01, zeta: 0.40, kappa: 150}
  cylinders:
    - {name: post, p0: [0.45, 0.16, 0.35], p1: [0.45, 0.16, 0.80], radius: 0.04, delta: 0.01, zeta: 0.40, kappa: 150}
expect:
  # Static obstacles: the case the paper guarantees. Nothing is violated, with either model.
  max_violation:
    ball: 0.0                   # m
    post: 0.0                   # m
    torque: 0.0
    joint_position: 0.0
    joint_velocity: 0.0
    ee_linear_velocity: 0.0
    ee_angular_velocity: 0.0
  min_clearance: {ball: 0.0, post: 0.0}          # m, segment model
  min_mesh_clearance: {ball: 0.0, post: 0.0}     # m, link meshes
  reflexes: none
  status: completed
