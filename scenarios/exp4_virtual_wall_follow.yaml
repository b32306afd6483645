name: exp4_virtual_wall_follow
description: >
  Robot follows a hand-held plate while avoiding the human's workspace behind a virtual wall
  (paper Sec. V-D2, Fig. 10): the end-effector pose reference is the plate's pose displaced
  0.25 m along its normal, turned into q_r by IK at 100 Hz. Virtual wall x = 0.6 m, delta 0.01,
  zeta 0.10, kappa 150. The plate moves in front of the wall, near it, then behind it.
include: ../configs/erg_paper.yaml
duration: 16.0        # s
seed: 4
perception:
  latency: 0.01       # s
  noise_std: 0.0005   # m per marker coordinate
  dropout: 0.0
reference:
  pose:
    plate:
      trace: {csv: traces/exp4_plate.csv, max_gap: 0.1}
      markers: [p1, p2, p3, p4]
      offset: 0.25    # m along the plate normal, upwards (the paper's 25 cm)
    ik: {iterations: 20, damping: 0.001}
obstacles:
  walls:
    - {name: wall, normal: [1, 0, 0], d: 0.6, delta: 0.01, zeta: 0.10, kappa: 150}
expect:
  # The paper: the hand follows where admissible, moves slower near the wall, never penetrates
  # it and converges to a steady-state admissible approximation when the plate is behind it.
  max_violation:
    wall: 0.0005              # m, the ERG's segment model
    torque: 0.0               # Nm
    joint_velocity: 0.0       # rad/s
    ee_linear_velocity: 0.0   # m/s
    ee_angular_velocity: 0.0  # rad/s
  min_clearance: {wall: {min: 0.0}}     # m
  # The link shells (PyBullet meshes) do cross the virtual wall: the segment model is the joint
  # axes, and delta = 0.01 m does not cover the links' ~6 cm radius (measured -2.2 cm; -5.2 cm
  # with the paper's terminal set alone, erg.terminal=[energy]).
  min_mesh_clearance: {wall: {min: -0.06, max: 0.0}}   # m
  windows:
    - {from: 4.5, to: 5.0, max_error: {qr_q: 0.03}}      # rad: plate held in front of the wall
    - {from: 8.5, to: 9.0, max_error: {qr_q: 0.03}}      # rad: plate held near the wall
    - from: 15.0                                          # plate held behind the wall
      to: 16.0
      max_error: {qr_qv: {min: 0.5}}                      # rad: the reference is not reached
      min_clearance: {wall: 0.01}                         # m: q stays delta in front
      max_ee_speed: 0.01                                  # m/s: and has settled there
  ik: {unreachable_events: {min: 1}}    # the pose behind the wall is out of reach: closest solution used
  status: completed
