name: exp5_human_static_reference_capsules
description: >
  Exp. 5 (the person reaching towards the robot holding q0) with ergsim's body model: capsules
  that cover the real links and the payload (robot.link_radii: panda). The fatter body is hit
  by both strikes, as in the paper: q_v is held within one perception period of the hit, but
  the robot is still moving away when the arm reaches it.
include: exp5_human_static_reference.yaml
robot:
  link_radii: panda
expect:
  windows:
    # The robot moves away from the approaching arm and head (further than the segments: the
    # capsules' surface is nearer) and keeps its distance.
    - {from: 0.0, to: 0.8, at: 0.5, label: moves away, max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 4.0, to: 4.8, at: 4.5, label: moves away, max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 8.7, to: 9.6, at: 9.2, label: moves away (head), max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_head: 0.1}}
    - {from: 12.5, to: 13.3, at: 13.0, label: moves away, max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 15.4, to: 16.2, at: 15.9, label: moves away (head and arm), max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_head: 0.1, operator_lower_arm: 0.1}}
    - {from: 19.0, to: 19.6, at: 19.5, label: moves away, max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    - {from: 22.5, to: 23.3, at: 23.0, label: moves away, max_ee_displacement: {min: 0.1}, max_error: {qr_q: {min: 0.3}}, violation_time_s: 0.0, min_clearance: {operator_lower_arm: 0.1}}
    # ... and comes back towards q0 once the person is far (rad; slower than the segments).
    - {from: 2.6, to: 2.9, min_error: {qr_q: 0.03}}
    - {from: 6.4, to: 7.7, min_error: {qr_q: 0.03}}
    - {from: 11.0, to: 11.2, min_error: {qr_q: 0.05}}
    - {from: 17.8, to: 17.9, min_error: {qr_q: 0.1}}
    - {from: 25.5, to: 27.0, min_error: {qr_q: 0.15}}
    # The strikes: faster than the robot can avoid, the lower arm's constraint is violated (as
    # the paper says) and q_v is held (Delta = 0) within 40 ms of the hit (10 ms latency, a 10 ms
    # perception period, a 10 ms ERG period; measured 0 and 25 ms); but the robot, which was
    # moving away, is hit at 0.6 m/s, not at standstill
    # (docs/experiments.md, "event by event").
    - {from: 20.4, to: 21.5, at: 21.0, label: strike (hit), violation_time_s: {min: 0.3}, hold_delay_s: 0.04, longest_hold_s: {min: 0.5}, max_ee_speed_violated: 0.8, standstill_s: {max: 0.05}}
    - {from: 27.4, to: 28.5, at: 28.0, label: strike (hit), violation_time_s: {min: 0.3}, hold_delay_s: 0.04, longest_hold_s: {min: 0.5}, max_ee_speed_violated: 0.8, standstill_s: {max: 0.05}}
  final_error: {qr_q: 0.15}                      # rad: on its way back to q0 after the 28 s strike (0.067)
  human:
    max_marker_speed: {min: 1.5, max: 2.0}       # m/s
    violation_time_s: {min: 1.0, max: 2.0}       # s: the two strikes (measured 1.42)
    delta_zero_fraction_perceived: 1.0           # Delta = 0 at every ERG tick that sees a violation
    delta_zero_fraction: 0.9                     # of the true violation time (measured 0.98)
    max_ee_speed: 0.8                            # m/s while violated (measured 0.63)
  min_clearance:
    operator_head: 0.1
    operator_upper_arm: 0.1
  max_violation:
    # No limit is passed: with the paper's terminal sets alone, after the retreats from the
    # strikes the held q_v's PD transient passed the angular speed limit beyond the 200 ms
    # horizon (0.15 rad/s over 2.5) and the joint range by 0.6 mrad; the speed and joint-range
    # terminal sets hold them (docs/terminal-limits.md).
    torque: 0.0
    joint_position: 0.0
    joint_velocity: 0.0
    ee_linear_velocity: 0.0
    ee_angular_velocity: 0.0
  reflexes: none
  status: completed
