"""A commented starting scenario (``ergsim new``) on ergsim's default configuration, every key
explained with its unit; it validates and runs as written (tests/scenario/test_starter.py).
"""

from __future__ import annotations

from ergsim.obstacles import KINDS

#: One example of each static obstacle kind, placed beside the starting reference's path (not on
#: it: the robot must not start within δ of one), with what its keys mean: (its name, its YAML).
OBSTACLES: dict[str, tuple[str, str]] = {
    "sphere": (
        "ball",
        """\
  spheres:                            # a ball: centre (m, robot base frame), radius (m)
    - {name: ball, center: [0.62, 0.0, 0.38], radius: 0.06, delta: 0.01, zeta: 0.4, kappa: 150}
""",
    ),
    "cylinder": (
        "post",
        """\
  cylinders:                          # a post: its axis from p0 to p1 (m), radius (m)
    - {name: post, p0: [0.45, 0.16, 0.35], p1: [0.45, 0.16, 0.8], radius: 0.04, delta: 0.01, zeta: 0.4, kappa: 150}
""",
    ),
    "box": (
        "table",
        """\
  boxes:                              # a table: centre (m), edge lengths (m), rpy_deg turns it
    - {name: table, center: [0.4, -0.5, 0.2], size: [0.5, 0.4, 0.1], rpy_deg: [0, 0, 0],
       delta: 0.01, zeta: 0.2, kappa: 150}
""",
    ),
    "wall": (
        "wall",
        """\
  walls:                              # a plane n·p = d: normal at normal_deg (deg about z), d (m)
    - {name: wall, normal_deg: 310, d: 0.75, delta: 0.01, zeta: 0.25, kappa: 100}
""",
    ),
}

#: The choices of ``ergsim new --obstacle``.
OBSTACLE_KINDS = tuple(OBSTACLES)

_HEADER = """\
# A starting scenario written by `ergsim new`: run it as it is (`ergsim run {file}`), then
# change it. Units are SI and angles in radians (keys ending in _deg excepted). What it does not
# say comes from ergsim's default configuration (the Panda's limits, gains and 2.5 kg payload,
# q0, the ERG with every terminal set, capsules around the links); `include: paper` would run
# the paper's method exactly. Every key: docs/scenario-reference.md.
{name_line:<38}# the output folder: outputs/{name}/
description: "{description}"
duration: {duration}                         # s
"""

_JOINT_REFERENCE = """\
reference:                            # q_r(t): piecewise constant, q_r = q0 before the first step
  joint_steps:
    - {t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}    # rad, from q0 to the front
    - {t: 3.5, q: [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}    # rad, then to the left
"""

_POSE_REFERENCE = """\
reference:                            # the end effector's pose over time; IK turns it into q_r
  pose:
    keyframes:                        # base frame: position (m), roll-pitch-yaw (deg)
      - {t: 0.0, position: [0.31, 0.0, 0.59], rpy_deg: [180, 0, -45]}   # where q0 puts the hand
      - {t: 2.0, position: [0.0, 0.55, 0.45], rpy_deg: [180, 0, -45]}   # minimum-jerk between
"""

_PERSON = """\
humans:                               # people: their markers' trace, the body parts built on them
  - name: visitor                     # its obstacles: visitor_head, visitor_upper_arm, visitor_lower_arm
    trace:                            # keyframes here; a recording: csv: or c3d: (a file)
      keyframes:                      # marker positions (m, base frame), minimum-jerk between
        - {t: 0.0, markers: {cap: [1.3, 0.6, 1.65], shoulder: [1.25, 0.45, 1.4],
                             elbow: [1.2, 0.42, 1.12], forearm: [1.15, 0.4, 0.95]}}
        - {t: 2.0, markers: {cap: [1.0, 0.5, 1.65], shoulder: [0.95, 0.35, 1.4],
                             elbow: [0.8, 0.3, 1.2], forearm: [0.65, 0.28, 1.1]}}   # reaches in
        - {t: 4.0, markers: {cap: [1.3, 0.6, 1.65], shoulder: [1.25, 0.45, 1.4],
                             elbow: [1.2, 0.42, 1.12], forearm: [1.15, 0.4, 0.95]}}   # and back
        - {t: 6.0, markers: {cap: [1.3, 0.6, 1.65], shoulder: [1.25, 0.45, 1.4],          # a trace
                             elbow: [1.2, 0.42, 1.12], forearm: [1.15, 0.4, 0.95]}}   # lasts the run
    head: {marker: cap, radius: 0.1, delta: 0.01, zeta: 0.4, kappa: 150}      # m, m, m, DSM gain
    upper_arm: {shoulder: shoulder, elbow: elbow, radius: 0.05, delta: 0.01, zeta: 0.4, kappa: 150}
    lower_arm: {elbow: elbow, forearm: forearm, wrist_shift: 0.14, radius: 0.05,   # wrist 0.14 m
                delta: 0.01, zeta: 0.4, kappa: 150}                                # past the forearm
perception: {latency: 0.01, noise_std: 0.001}   # s, m: how the markers reach the ERG
"""

_OBSTACLES_HEADER = """\
obstacles:                            # delta: the margin kept (m); zeta: where the obstacle starts
                                      # to push q_v away (m); kappa: its term's gain in the DSM
"""

_EXPECT = """\
expect:                               # what must hold (ergsim run --check): bound any summary metric
  status: completed
{bounds}"""


def starter_scenario(
    name: str = "first",
    obstacles: tuple[str, ...] = ("sphere",),
    person: bool = False,
    pose: bool = False,
    file: str = "first.yaml",
) -> str:
    """A starting scenario: an obstacle of each kind of ``obstacles`` (:data:`OBSTACLE_KINDS`, else
    ValueError), a person reaching in (``person``), a pose reference (``pose``); ``file``: where it goes."""
    unknown = [kind for kind in obstacles if kind not in OBSTACLES]
    if unknown:
        raise ValueError(f"unknown obstacle kind {unknown[0]!r}; expected one of {', '.join(OBSTACLE_KINDS)}")
    kinds = list(dict.fromkeys(obstacles))
    parts = [KINDS[kind].group for kind in kinds]
    what = ["a pose reference" if pose else "two joint steps"]
    what += [", ".join(parts)] if parts else []
    what += ["a person reaching in"] if person else []
    text = _HEADER.format(
        name=name, name_line=f"name: {name}", file=file, duration="6.0", description="A start, " + "; ".join(what)
    )
    text += _POSE_REFERENCE if pose else _JOINT_REFERENCE
    if kinds:
        text += _OBSTACLES_HEADER + "".join(OBSTACLES[kind][1] for kind in kinds)
    if person:
        text += _PERSON
    bounds = f"  max_violation: {{{OBSTACLES[kinds[0]][0]}: 0.0}}        # m: never inside it\n" if kinds else ""
    return text + _EXPECT.format(bounds=bounds)
