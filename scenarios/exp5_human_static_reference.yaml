name: exp5_human_static_reference
description: >
  Dynamic obstacle environment, robot in its initial configuration (paper Sec. V-E1, Figs. 11-12):
  the robot holds q0 while a person's right arm and head, tracked by motion capture at 100 Hz,
  approach and leave. Twice slowly, once with the head, then twice fast (peak hand speed
  ~2.5 m/s, faster than the robot can retreat). Head: sphere r 0.10 m on the cap marker; upper
  and lower arm: cylinders r 0.05 m (the forearm marker shifted 0.14 m to the wrist); delta 0.01,
  zeta 0.40, kappa 150 (paper's values). The trace is a Vicon Nexus C3D (mm, capture frame).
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
  # The paper: the robot moves away and comes back to q0 once the person has gone; where the
  # person is faster than the robot the arm constraint is violated, Delta = 0 and q_v stops.
  max_error: {qr_q: {min: 0.3}}                  # rad: it does move away
  final_error: {qr_q: 0.02}                      # rad: and returns to q0
  human:
    max_marker_speed: 2.5                        # m/s: over twice the robot's fastest (1.18 m/s)
    violation_time_s: {min: 0.05, max: 0.5}      # s: the fast reaches do hit the robot
    delta_zero_fraction_perceived: 1.0           # Delta = 0 at every ERG tick the ERG sees a violation
    # Ground truth: perception (10 ms latency, 100 Hz) sees the hit late, so Delta = 0 for ~88 %
    # of the violation time, and the robot is not still: it was retreating at ~0.5 m/s (max 0.69).
    delta_zero_fraction: 0.8
    max_ee_speed: 1.0                            # m/s
  min_clearance:
    operator_head: 0.0                           # m: slow approaches are avoided
    operator_upper_arm: 0.0
  max_violation:
    torque: 0.0
    joint_position: 0.0
    joint_velocity: 0.0
    ee_linear_velocity: 0.0
    # q_v held for longer than the 200 ms horizon while the arm is near: the held trajectory then
    # runs past what was checked, and E_term = 12 J bounds energy, not speed (measured 0.035 rad/s).
    ee_angular_velocity: 0.06                    # rad/s
  status: completed
