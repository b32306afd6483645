# The paper's ERG parameters (Sec. V-B and V-C, Exp. 1). SI units, angles in rad.
include: panda.yaml
robot:
  # The paper's model of the arm: the segments between the joint origins, of no thickness (δ and ζ
  # stand for the links' size). ergsim's default is `panda`, capsules that cover the real links
  # and the payload, so that δ is a distance from the robot's surface (docs/body-model.md).
  link_radii: none
rates: {control: 1000, erg: 100, perception: 100}   # Hz
erg:
  enabled: true
  update: safeguarded        # or literal: eq. (12) as written (docs/experiments.md, "The discrete update")
  eta: 0.05                  # rad, attraction smoothing, eq. (14)
  prediction: {dt: 0.002, steps: 100}               # s, and samples: a 200 ms horizon
  # Terminal sets after the 200 ms horizon: the paper's energy bound (41); Gamma(q_v), which keeps
  # the arm off static obstacles (docs/terminal-clearance.md); Gamma_q(q_v), which keeps every joint
  # in its range, and the speed and torque sets, which bound the joint and end-effector speeds and
  # the joint torques on the closed loop linearised at q_v (docs/terminal-limits.md). [energy]
  # alone is the paper's method.
  terminal: [energy, clearance, joint_range, speed, torque]
  terminal_energy: {e_term: 12.0, kappa: 7.5}       # J; eq. (41)
  terminal_clearance: {kappa: 7.5}                  # on Gamma(q_v) - V, J
  terminal_joint_range: {kappa: 7.5}                # on Gamma_q(q_v) - V, J
  terminal_speed: {kappa: 70.0}                     # on the speed limits less their bounds, rad/s and m/s
  terminal_torque: {kappa: 9.0}                     # on the torque limits less their bounds, Nm
  torque: {kappa: 9.0}                              # eq. (34)
  joint_position: {kappa: 115.0, delta: 0.1, zeta: 0.15}   # delta, zeta in rad; eqs. (16), (35)
  joint_velocity: {kappa: 70.0}                     # eq. (36)
  ee_velocity: {kappa: 70.0}                        # eq. (37)
