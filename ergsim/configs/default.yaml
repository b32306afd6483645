# ergsim's recommended configuration, what a scenario without `include:` gets: the Panda
# (panda.yaml), the ERG with every terminal set (erg_paper.yaml: the obstacles, the joint range,
# the speeds and the torques held after the horizon) and the capsule body that covers the real
# links and the payload, so that δ is a distance from the robot's surface (docs/body-model.md).
# SI units, rad.
include: erg_paper.yaml
robot:
  link_radii: panda
