"""Make the marker traces of the human scenarios (Exp. 4-6), so they can be regenerated and reviewed.

    .venv/bin/python scenarios/traces/make_traces.py

Every motion is written as minimum-jerk keyframes in the robot base frame (m, s), then sampled at
100 Hz like a Vicon recording and written out:

- ``exp4_plate.csv``: a hand-held plate (4 markers, 0.2 m square) that moves in front of a virtual
  wall at x = 0.6 m and then behind it;
- ``exp5_operator.c3d``: a person's cap, right shoulder, elbow and forearm markers, as Vicon Nexus
  exports them (mm, "Operator:" label prefix, in the capture frame of CAPTURE_FRAME, with short
  occlusions of the forearm marker); the person reaches for the robot slowly twice, leans in with
  the head, then reaches twice fast (peak hand speed ~2.5 m/s, faster than the robot can retreat);
- ``exp6_operator.csv`` and ``exp6_plate.csv``: a person holding the plate in the left hand and
  moving it near their own right arm and head, with one plate marker hidden for 0.3 s.

The geometry: the robot stands at the origin, the person faces it from x ≈ 1 m (their right side
towards +y). Upper arm 0.30 m, forearm marker 0.13 m below the elbow, wrist 0.27 m from the elbow
(the scenarios' wrist_shift is 0.14 m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ergsim.human import keyframe_trace, write_c3d_trace, write_csv_trace
from ergsim.pose import rotation_from_rpy_deg

HERE = Path(__file__).resolve().parent
RATE = 100.0  # Hz, the paper's Vicon
UPPER_ARM = 0.30  # m
FOREARM_MARKER = 0.13  # m from the elbow
#: The scenario's `frame:` for the C3D file: p_base = R p_capture + t, R from rpy_deg (deg),
#: t in m. The file is written in the capture frame, i.e. p_capture = Rᵀ (p_base − t).
CAPTURE_FRAME = {"translation": [2.0, 1.5, 0.8], "rpy_deg": [0.0, 0.0, 90.0]}


def unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def arm(shoulder, upper_direction, fore_direction) -> dict[str, list[float]]:
    """Shoulder, elbow and forearm marker from the directions of the upper arm and forearm."""
    shoulder = np.asarray(shoulder, dtype=float)
    elbow = shoulder + UPPER_ARM * unit(upper_direction)
    forearm = elbow + FOREARM_MARKER * unit(fore_direction)
    return {"shoulder": shoulder.tolist(), "elbow": elbow.tolist(), "forearm": forearm.tolist()}


def reach(shoulder, target) -> dict[str, list[float]]:
    """The arm stretched from the shoulder towards ``target`` (slightly bent at the elbow)."""
    direction = unit(np.asarray(target) - np.asarray(shoulder))
    upper = direction + np.array([0.0, 0.0, 0.15])
    return arm(shoulder, upper, direction)


def pose(cap, arm_markers) -> dict[str, list[float]]:
    """Every marker of the person: the cap and the right arm's."""
    return {"cap": [float(v) for v in cap], **arm_markers}


# -- Exp. 5: the robot holds q0 while the person approaches -----------------------------------

STAND = np.array([1.05, 0.20, 0.75])  # right shoulder, standing back
LEAN = np.array([0.85, 0.15, 0.75])  # right shoulder, leaning in
CAP_STAND = np.array([1.10, 0.0, 1.00])
CAP_LEAN = np.array([0.90, 0.0, 0.98])
ARM_DOWN = ((0.05, 0.0, -1.0), (-0.4, 0.0, -1.0))
ROBOT_WRIST = np.array([0.30, 0.0, 0.70])  # the robot's wrist at q0
ROBOT_HAND = np.array([0.31, 0.0, 0.55])  # just below its flange at q0


def rest(cap=CAP_STAND, shoulder=STAND) -> dict[str, list[float]]:
    return pose(cap, arm(shoulder, *ARM_DOWN))


def exp5_keyframes() -> list[tuple[float, dict]]:
    head_in = np.array([0.50, 0.0, 0.86])
    return [
        (0.0, rest()),
        (1.0, rest()),
        (3.0, pose(CAP_LEAN, reach(LEAN, ROBOT_WRIST))),  # slow reach (2 s)
        (4.5, pose(CAP_LEAN, reach(LEAN, ROBOT_WRIST))),
        (6.0, rest()),
        (7.0, rest()),
        (9.0, pose(head_in, arm(LEAN, *ARM_DOWN))),  # the head leans in (2 s)
        (10.5, pose(head_in, arm(LEAN, *ARM_DOWN))),
        (12.0, rest()),
        (13.0, rest()),
        (14.5, pose(CAP_LEAN, reach(LEAN, ROBOT_HAND))),  # a second slow reach, lower
        (15.5, pose(CAP_LEAN, reach(LEAN, ROBOT_HAND))),
        (17.0, rest()),
        (18.0, pose(CAP_STAND, arm(LEAN, *ARM_DOWN))),
        (18.3, pose(CAP_LEAN, reach(LEAN, ROBOT_WRIST))),  # fast reach (0.3 s)
        (19.3, pose(CAP_LEAN, reach(LEAN, ROBOT_WRIST))),
        (20.5, rest()),
        (21.5, pose(CAP_STAND, arm(LEAN, *ARM_DOWN))),
        (21.75, pose(CAP_LEAN, reach(LEAN, ROBOT_HAND))),  # fast reach (0.25 s)
        (22.5, pose(CAP_LEAN, reach(LEAN, ROBOT_HAND))),
        (24.0, rest()),
        (30.0, rest()),
    ]


# -- The plate: 4 markers on a 0.2 m square --------------------------------------------------

PLATE_HALF = 0.10


def plate(center, yaw_deg: float = -45.0) -> dict[str, list[float]]:
    """Markers p1..p4 of a horizontal plate; p1 -> p2 is the plate's x axis (yaw about z, deg).

    At yaw -45 deg the end effector pointing down at the plate has the orientation of q0."""
    rotation = rotation_from_rpy_deg([0.0, 0.0, yaw_deg])
    order = [(-1, -1), (1, -1), (1, 1), (-1, 1)]  # p1 -> p2 along the plate's +x
    center = np.asarray(center, dtype=float)
    return {
        f"p{i + 1}": (center + rotation @ np.array([PLATE_HALF * a, PLATE_HALF * b, 0.0])).tolist()
        for i, (a, b) in enumerate(order)
    }


def exp4_keyframes() -> list[tuple[float, dict]]:
    # The end-effector target is 0.25 m above the plate centre; the wall is at x = 0.6 m.
    start = plate([0.31, 0.0, 0.34])
    return [
        (0.0, start),
        (1.0, start),
        (3.0, plate([0.45, 0.20, 0.25])),  # in front of the wall
        (5.0, plate([0.45, 0.20, 0.25])),
        (7.0, plate([0.50, -0.20, 0.35], -30.0)),  # near the wall
        (9.0, plate([0.50, -0.20, 0.35], -30.0)),
        (11.0, plate([0.80, -0.05, 0.30])),  # behind the wall
        (16.0, plate([0.80, -0.05, 0.30])),
    ]


# -- Exp. 6: the person moves the plate near their own arm and head ---------------------------


def exp6_keyframes() -> tuple[list, list]:
    far = [0.35, -0.25, 0.30]
    person = [
        (0.0, rest()),
        (4.0, rest()),
        (6.0, pose(CAP_STAND, reach(LEAN, [0.45, 0.25, 0.55]))),  # the right arm comes in
        (9.0, pose(CAP_STAND, reach(LEAN, [0.45, 0.25, 0.55]))),
        (11.0, rest()),
        (13.0, pose(np.array([0.62, -0.05, 0.90]), arm(LEAN, *ARM_DOWN))),  # the head comes in
        (16.0, pose(np.array([0.62, -0.05, 0.90]), arm(LEAN, *ARM_DOWN))),
        (18.0, rest()),
        (30.0, rest()),
    ]
    plate_frames = [
        (0.0, plate([0.31, 0.0, 0.34])),
        (1.0, plate([0.31, 0.0, 0.34])),
        (3.0, plate(far)),  # far from the person: the robot follows
        (4.5, plate(far)),
        (6.5, plate([0.45, 0.22, 0.30])),  # right under their right arm
        (9.5, plate([0.45, 0.22, 0.30])),
        (11.5, plate(far)),
        (12.5, plate(far)),
        (14.0, plate([0.55, -0.05, 0.45])),  # in front of their face
        (16.5, plate([0.55, -0.05, 0.45])),
        (18.5, plate([0.40, 0.10, 0.30])),  # back, away from the person
        (30.0, plate([0.40, 0.10, 0.30])),
    ]
    return person, plate_frames


def occlude(trace, marker: str, start: float, stop: float):
    """A copy of ``trace`` with ``marker`` unseen between ``start`` and ``stop`` (s)."""
    positions = trace.positions.copy()
    hidden = (trace.times >= start) & (trace.times < stop)
    positions[hidden, trace.index(marker)] = np.nan
    return type(trace)(trace.markers, trace.times, positions, trace.source, trace.interpolation)


def to_capture_frame(trace):
    """Robot base -> capture frame (the inverse of the scenario's `frame:`)."""
    rotation = rotation_from_rpy_deg(CAPTURE_FRAME["rpy_deg"])
    translation = np.asarray(CAPTURE_FRAME["translation"])
    return trace.transformed(rotation.T, -rotation.T @ translation)


def main() -> None:
    exp4 = keyframe_trace(exp4_keyframes(), "exp4 plate keyframes").resampled(RATE)
    write_csv_trace(HERE / "exp4_plate.csv", exp4)

    exp5 = keyframe_trace(exp5_keyframes(), "exp5 operator keyframes").resampled(RATE)
    for start in (2.2, 8.1, 19.0):  # short occlusions of the forearm marker (50 ms, under max_gap)
        exp5 = occlude(exp5, "forearm", start, start + 0.05)
    labels = {"cap": "CAP", "shoulder": "RSHO", "elbow": "RELB", "forearm": "RFRM"}
    exp5 = type(exp5)(
        tuple(labels[m] for m in exp5.markers), exp5.times, exp5.positions, exp5.source, exp5.interpolation
    )
    write_c3d_trace(HERE / "exp5_operator.c3d", to_capture_frame(exp5), units="mm", subject="Operator")

    person, plate_frames = exp6_keyframes()
    write_csv_trace(HERE / "exp6_operator.csv", keyframe_trace(person, "exp6 operator keyframes").resampled(RATE))
    plate_trace = keyframe_trace(plate_frames, "exp6 plate keyframes").resampled(RATE)
    write_csv_trace(HERE / "exp6_plate.csv", occlude(plate_trace, "p3", 7.0, 7.3))
    for name in ("exp4_plate.csv", "exp5_operator.c3d", "exp6_operator.csv", "exp6_plate.csv"):
        print(f"wrote {HERE / name} ({(HERE / name).stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
