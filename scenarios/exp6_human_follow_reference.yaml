name: exp6_human_follow_reference
description: >
  Dynamic obstacle environment, robot following a reference object (paper Sec. V-E2, Figs. 1,
  13): the person holds the plate (pose reference, 0.25 m above it, IK at 100 Hz) in the left
  hand, on the paper's timeline: far from them at 1.1 and 11.4 s, under their own right arm at
  6.2 and 17.3 s, in front of their face at 8.9 s; at 25.2 s the right arm comes down fast on
  the robot (1.9 m/s at the wrist, under ISO 13855's 2.0 m/s) and rests there 0.8 s. Head
  sphere r 0.10 m, arm cylinders r 0.05 m, delta 0.01, zeta 0.40, kappa 150 (paper's values);
  one plate marker is hidden for 0.3 s (held for max_gap, then reported lost). Traces made by
  traces/make_traces.py.
include: ../configs/erg_paper.yaml
duration: 30.0        # s
seed: 6
perception:
  latency: 0.01       # s
  noise_std: 0.001    # m per marker coordinate
  dropout: 0.01
humans:
  - name: operator
    trace: {csv: traces/exp6_operator.csv, max_gap: 0.1}
    head: {marker: cap, radius: 0.10, delta: 0.01, zeta: 0.40, kappa: 150}
    upper_arm: {shoulder: shoulder, elbow: elbow, radius: 0.05, delta: 0.01, zeta: 0.40, kappa: 150}
    lower_arm: {elbow: elbow, forearm: forearm, wrist_shift: 0.14, radius: 0.05, delta: 0.01, zeta: 0.40, kappa: 150}
reference:
  pose:
    plate:
      trace: {csv: traces/exp6_plate.csv, max_gap: 0.1}
      markers: [p1, p2, p3, p4]
      offset: 0.25    # m
    ik: {iterations: 20, damping: 0.001}
expect:
  # The paper (Sec. V-E2, Fig. 13), event by event. Each window's `at` is the paper's time.
  windows:
    # The person far: the robot reaches the plate's pose (rad).
    - {from: 0.9, to: 1.4, at: 1.1, label: reaches, min_error: {qr_q: 0.03}}
    - {from: 11.2, to: 11.7, at: 11.4, label: reaches, min_error: {qr_q: 0.03}}
    # The plate near the arm or the head: q_r is not steady-state admissible (the robot's body
    # at q_r within delta of the arm or the head), and q_v stops short of it at an admissible
    # approximation (drifting less than 0.1 rad, perception noise), keeping its distance.
    - {from: 6.4, to: 6.9, at: 6.2, label: arm near, min_reference_clearance: {max: 0.01}, min_error: {qr_qv: {min: 0.3}}, max_qv_drift: 0.1, violation_time_s: 0.0, min_clearance: {operator_upper_arm: 0.1, operator_lower_arm: 0.1}}
    - {from: 8.9, to: 9.4, at: 8.9, label: head near, min_reference_clearance: {max: 0.01}, min_error: {qr_qv: {min: 0.3}}, max_qv_drift: 0.1, violation_time_s: 0.0, min_clearance: {operator_head: 0.1}}
    - {from: 17.0, to: 17.7, at: 17.3, label: arm near, min_reference_clearance: {max: 0.01}, min_error: {qr_qv: {min: 0.3}}, max_qv_drift: 0.1, violation_time_s: 0.0, min_clearance: {operator_upper_arm: 0.1, operator_lower_arm: 0.1}}
    # The paper: the arm comes in faster than the robot can retreat, the robot stands still for
    # about 1.5 s, a constraint violation at zero energy. Here the paper's segments get away by
    # 29 mm (docs/experiments.md, "event by event"): the robot's pose is struck (q_r inadmissible), Delta = 0
    # for a moment, and the robot moves 0.46 m out of the way; nothing is violated.
    # Δ falls to 0.032, not 0 as in the paper: the speed terminal set slows the approach (docs/experiments.md, "The default terminal sets").
    - {from: 24.9, to: 27.5, at: 25.2, label: strike (gets away), min_reference_clearance: {max: 0.0}, min_dsm: {max: 0.1}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: {min: 0.0, max: 0.05}}, max_ee_displacement: {min: 0.2}}
    # Following the plate again (rad).
    - {from: 21.0, to: 24.0, min_error: {qr_q: 0.03}}
  min_clearance:
    operator_head: 0.1          # m (segment model; measured 0.28)
    operator_upper_arm: 0.1     # m (measured 0.23)
  human:
    max_marker_speed: {min: 1.0, max: 2.0}       # m/s (measured 1.33; the wrist 1.88)
    violation_time_s: 0.0                        # s: the segments get away
  final_error: {qr_q: 0.03}     # rad: back to following at the end (measured 0.017)
  ik: {unreachable_events: 0}
  max_violation:
    torque: 0.0
    joint_position: 0.0
    joint_velocity: 0.0
    ee_linear_velocity: 0.0
    ee_angular_velocity: 0.0
  reflexes: none
  status: completed
