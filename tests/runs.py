"""Short real scenarios for the run and command-line tests."""

from pathlib import Path

from tests.paths import CONFIGS

SHORT = """\
name: {name}
description: A 0.4 s step towards a wall (test scenario)
include: {configs}/erg_paper.yaml
duration: 0.4
erg:
  ee_velocity: {{enabled: false}}
reference:
  joint_steps:
    - {{t: 0.1, q: [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}}
obstacles:
  walls:
    - {{name: wall, normal_deg: 310, d: 0.55, delta: 0.01, zeta: 0.25, kappa: 100}}
  spheres:
    - {{name: ball, center: [0.3, 0.5, 0.5], radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}}
expect:
  max_violation: {{wall: 0.0005, torque: 0.0}}
  min_mesh_clearance: {{wall: 0.0}}
  status: completed
"""


def short_scenario(directory: Path, name: str = "short", expect_extra: str = "") -> Path:
    """A real scenario file in ``directory``: 0.4 s, a wall and a sphere, four checks;
    ``expect_extra`` (lines indented by two spaces) adds checks to its expect: block."""
    path = directory / f"{name}.yaml"
    text = SHORT.format(name=name, configs=CONFIGS)
    path.write_text(text + expect_extra)
    return path
