"""Short real scenarios shared by the run, command-line, plot and override tests: the paper's
Exp. 3 wall next to a joint step; and a command started as from a terminal."""

import signal
import subprocess
from pathlib import Path

from tests.paths import CONFIGS

#: The Exp. 3 wall (normal 310° in the base xy plane, 0.55 m from the base) as a scenario entry.
EXP3_WALL = "{name: wall, normal_deg: 310, d: 0.55, delta: 0.01, zeta: 0.25, kappa: 100}"
QA = "[0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]"
QB = "[0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]"


def wall_scenario_text(
    name: str, description: str, duration: float, step: str = QB, body: str = "", obstacles: str = ""
) -> str:
    """A scenario of the paper's robot and ERG: one joint step (to ``step``) at 0.1 s next to the
    Exp. 3 wall; ``body`` (top-level YAML) and ``obstacles`` (entries of the obstacles section)
    are added."""
    return (
        f"name: {name}\ndescription: {description}\ninclude: {CONFIGS / 'erg_paper.yaml'}\nduration: {duration}\n"
        f"{body}reference:\n  joint_steps:\n    - {{t: 0.1, q: {step}}}\n"
        f"obstacles:\n  walls:\n    - {EXP3_WALL}\n{obstacles}"
    )


SHORT_EXPECT = """\
expect:
  max_violation: {wall: 0.0005, torque: 0.0}
  min_mesh_clearance: {wall: 0.0}
  status: completed
"""


def short_scenario(directory: Path, name: str = "short", expect_extra: str = "") -> Path:
    """A real scenario file in ``directory``: 0.4 s, the wall and a sphere, four checks;
    ``expect_extra`` (lines indented by two spaces) adds checks to its expect: block."""
    path = directory / f"{name}.yaml"
    text = wall_scenario_text(
        name,
        "A 0.4 s step towards a wall (test scenario)",
        0.4,
        body="erg:\n  ee_velocity: {enabled: false}\n",
        obstacles=(
            "  spheres:\n    - {name: ball, center: [0.3, 0.5, 0.5], radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}\n"
        ),
    )
    path.write_text(text + SHORT_EXPECT + expect_extra)
    return path


def start_as_from_a_terminal(command: list) -> subprocess.Popen:
    """``command`` started with its output piped (text) and SIGINT at its default, as from a
    terminal: a suite started in the background (without job control) inherits SIGINT ignored,
    Python keeps ignoring it in the children, and a test's Ctrl-C would be lost."""
    return subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
