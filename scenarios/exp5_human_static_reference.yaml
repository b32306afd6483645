name: exp5_human_static_reference
description: >
  Dynamic obstacle environment, robot in its initial configuration (paper Sec. V-E1, Figs. 11-12):
  the robot holds q0 while a person's right arm and head, tracked by motion capture at 100 Hz,
  approach and leave, on the paper's timeline (Fig. 12): the arm, the head or both come closest
  at 0.5, 4.5, 9.2, 13.0, 15.9, 19.5 and 23.0 s (at most 0.8 m/s) and the arm comes down fast on
  the robot's forearm at 21 and 28 s (at most 1.9 m/s at the wrist, under ISO 13855's 2.0 m/s).
  Head: sphere r 0.10 m on the cap marker; upper and lower arm: cylinders r 0.05 m (the forearm
  marker shifted 0.14 m to the wrist); delta 0.01, zeta 0.40, kappa 150 (paper's values). The
  trace is a Vicon Nexus C3D (mm, capture frame), made by traces/make_traces.py.
include: ../configs/erg_paper.yaml
duration: 30.0        # s
seed: 5
perception:
  latency: 0.01       # s
  noise_std: 0.001    # m per marker coordinate
  dropout: 0.01       # probability a 10 ms sample is lost
humans:
  - name: operator
    trace:
      c3d: traces/exp5_operator.c3d
      markers: {cap: CAP, shoulder: RSHO, elbow: RELB, forearm: RFRM}   # labels after "Operator:"
      frame: {translation: [2.0, 1.5, 0.8], rpy_deg: [0, 0, 90]}   # capture frame -> robot base
      max_gap: 0.1    # s
    head: {marker: cap, radius: 0.10, delta: 0.01, zeta: 0.40, kappa: 150}
    upper_arm: {shoulder: shoulder, elbow: elbow, radius: 0.05, delta: 0.01, zeta: 0.40, kappa: 150}
    lower_arm: {elbow: elbow, forearm: forearm, wrist_shift: 0.14, radius: 0.05, delta: 0.01, zeta: 0.40, kappa: 150}
expect:
  # The paper (Sec. V-E1, Fig. 12), event by event. Each window's `at` is the paper's time.
  windows:
    # The robot moves away from the approaching arm and head and keeps a safe distance.
    - {from: 0.0, to: 0.8, at: 0.5, label: moves away, max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 4.0, to: 4.8, at: 4.5, label: moves away, max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 8.7, to: 9.6, at: 9.2, label: moves away (head), max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_head: 0.1}}
    - {from: 12.5, to: 13.3, at: 13.0, label: moves away, max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 15.4, to: 16.2, at: 15.9, label: moves away (head and arm), max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_head: 0.1, operator_lower_arm: 0.1}}
    - {from: 19.0, to: 19.6, at: 19.5, label: moves away, max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 22.5, to: 23.3, at: 23.0, label: moves away, max_ee_displacement: {min: 0.05}, max_error: {qr_q: {min: 0.2}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    # ... and is back at q0 once the person is far (rad).
    - {from: 2.6, to: 2.9, min_error: {qr_q: 0.03}}
    - {from: 6.4, to: 7.7, min_error: {qr_q: 0.03}}
    - {from: 11.0, to: 11.2, min_error: {qr_q: 0.03}}
    - {from: 17.8, to: 17.9, min_error: {qr_q: 0.05}}
    - {from: 25.5, to: 27.0, min_error: {qr_q: 0.03}}
    # The paper: faster than the robot can avoid, the arm constraint is violated, Delta = 0 and
    # q_v stops. Here, with the paper's segments, the robot gets away from a 1.9 m/s strike by
    # 16-36 mm (docs/experiments.md, "event by event"): q0 is struck (q_r inadmissible), Delta = 0 for a
    # moment, and the robot moves 0.27-0.36 m out of the way, but nothing is violated.
    # Δ falls to 0.098, not 0 as in the paper: the speed terminal set slows the approach (docs/experiments.md, "The default terminal sets").
    - {from: 20.4, to: 21.5, at: 21.0, label: strike (gets away), min_reference_clearance: {max: 0.0}, min_dsm: {max: 0.1}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: {min: 0.0, max: 0.05}}, max_ee_displacement: {min: 0.2}}
    - {from: 27.4, to: 28.5, at: 28.0, label: strike (gets away), min_reference_clearance: {max: 0.0}, min_dsm: {max: 0.0}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: {min: 0.0, max: 0.05}}, max_ee_displacement: {min: 0.2}}
  # rad: back at q0 at the end (measured 0.047: the speed terminal set slows the return after the
  # last strike at 27.5 s; 0.020 without it)
  final_error: {qr_q: 0.06}
  human:
    max_marker_speed: {min: 1.5, max: 2.0}       # m/s: the strikes, under ISO 13855's 2.0 m/s
    violation_time_s: 0.0                        # s: the segments get away every time
  min_clearance:
    operator_head: 0.1                           # m (measured 0.22)
    operator_upper_arm: 0.1                      # m (measured 0.24)
  max_violation:
    # No limit is passed: with the paper's terminal sets alone the escapes from the strikes ran
    # into a joint's range by 2.3 mrad and past the end effector's angular speed limit by
    # 0.046 rad/s, beyond the 200 ms horizon; the joint-range and speed terminal sets hold them
    # (docs/terminal-limits.md).
    torque: 0.0
    joint_position: 0.0
    joint_velocity: 0.0
    ee_linear_velocity: 0.0
    ee_angular_velocity: 0.0
  reflexes: none
  status: completed
