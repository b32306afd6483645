# The ERG's tightening for plant.preset: panda_identified (docs/terminal-limits.md, "The identified
# plant"): the ERG keeps this share of each limit less than Franka's, so that the friction, the
# inertial errors, libfranka's torque filter, rate limiter and delay, and the sensing the preset
# models do not carry the real robot over. Include it beside configs/erg_paper.yaml:
#   include: [../configs/erg_paper.yaml, ../configs/tightening_identified.yaml]
# Calibrated with `ergsim campaign --kind limits --plant identified` on 200 scenes: 0.3 is the
# smallest margin tried with no reflex (0.2 left 3 of 200); the calibration and its price in
# time to reach: docs/terminal-limits.md.
erg:
  joint_velocity: {margin: 0.3}    # the ERG keeps 70 % of each joint speed limit
  ee_velocity: {margin: 0.3}       # and 70 % of the end-effector speed limits
