name: exp6_human_follow_reference_capsules
description: >
  Exp. 6 (following the plate a person holds, near their head and arm) with ergsim's body
  model: capsules that cover the real links and the payload (robot.link_radii: panda).
include: exp6_human_follow_reference.yaml
robot:
  link_radii: panda
expect:
  windows:
    - {from: 0.9, to: 1.4, at: 1.1, label: reaches, min_error: {qr_q: 0.03}}
    - {from: 11.2, to: 11.7, at: 11.4, label: reaches, min_error: {qr_q: 0.03}}
    # The capsules stop further short (their surface is nearer the person).
    # q_v drifts 0.133 rad here, not under 0.1: with the speed terminal set Δ stays above 0 and the repulsion moves q_v away (docs/experiments.md, "The default terminal sets").
    - {from: 6.4, to: 6.9, at: 6.2, label: arm near, min_reference_clearance: {max: 0.01}, min_error: {qr_qv: {min: 0.5}}, max_qv_drift: 0.15, violation_time_s: 0.0, min_clearance: {operator_upper_arm: 0.1, operator_lower_arm: 0.1}}
    - {from: 8.9, to: 9.4, at: 8.9, label: head near, min_reference_clearance: {max: 0.01}, min_error: {qr_qv: {min: 0.5}}, max_qv_drift: 0.1, violation_time_s: 0.0, min_clearance: {operator_head: 0.1}}
    # q_v drifts 0.117 rad here, not under 0.1: with the speed terminal set Δ stays above 0 and the repulsion moves q_v away (docs/experiments.md, "The default terminal sets").
    - {from: 17.0, to: 17.7, at: 17.3, label: arm near, min_reference_clearance: {max: 0.01}, min_error: {qr_qv: {min: 0.5}}, max_qv_drift: 0.15, violation_time_s: 0.0, min_clearance: {operator_upper_arm: 0.1, operator_lower_arm: 0.1}}
    # The strike hits the capsules, as in the paper: violated for 1.5 s, q_v held within 40 ms
    # of the hit (10 ms latency, 10 ms perception and ERG periods; measured 28 ms) and for
    # about the paper's 1.5 s (measured 1.52 s); but the robot was moving away and is hit at
    # 0.87 m/s, and its PD transient about the held q_v rings on (the hand below 0.01 m/s for
    # 0.02 s at most), so not at zero energy (docs/experiments.md, "event by event").
    - {from: 24.9, to: 27.5, at: 25.2, label: strike (hit), violation_time_s: {min: 1.0, max: 2.0}, hold_delay_s: 0.04, longest_hold_s: {min: 1.2, max: 1.8}, max_ee_speed_violated: 1.0, standstill_s: {max: 0.05}}
    - {from: 21.0, to: 24.0, min_error: {qr_q: 0.03}}
  min_clearance:
    operator_head: 0.1          # m (measured 0.19)
    operator_upper_arm: 0.1     # m (measured 0.14)
  human:
    max_marker_speed: {min: 1.0, max: 2.0}       # m/s
    violation_time_s: {min: 1.0, max: 2.0}       # s: the strike (measured 1.53)
    delta_zero_fraction_perceived: 1.0           # Delta = 0 at every ERG tick that sees a violation
    delta_zero_fraction: 0.9                     # of the true violation time (measured 0.98)
  final_error: {qr_q: 0.03}     # rad (measured 0.018)
  ik: {unreachable_events: 0}
  max_violation:
    torque: 0.0
    joint_position: 0.0
    joint_velocity: 0.0
    ee_linear_velocity: 0.0
    ee_angular_velocity: 0.0
  reflexes: none
  status: completed
