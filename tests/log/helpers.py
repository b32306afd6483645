"""Helpers of the log tests: a sample run written with RunLog and the messages it must read back as."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ergsim.log import RunLog, decoded
from ergsim.log.scene import frame_transforms, scene_update
from ergsim.obstacles.cylinder import CylinderConstraint
from ergsim.obstacles.sphere import SphereConstraint
from ergsim.obstacles.wall import WallConstraint

FOXGLOVE_SCHEMAS = Path(__file__).resolve().parents[2].parent / "shared" / "foxglove-schemas"
#: Logs of the format before this one (JSON channels), written by ergsim at commit ec78499.
OLD_FORMAT = Path(__file__).resolve().parent / "data"

VERSIONS = {"ergsim": "0.1.0", "pinocchio": "3.1.0", "pybullet": "3.2.6"}
RESOLVED_YAML = "name: sample\nrobot: {payload: 2.5}\nerg: {eta: 0.05}\n"
SOURCE_YAML = b"# the original file\nname: sample\nerg:\n  eta: 0.05\n"
TERMS = ("torque", "joint_position", "joint_velocity", "terminal_energy")
OBSTACLES = ("wall", "box.1")  # a name with a dot on purpose
PERCEIVED = ("box.1",)  # of OBSTACLES, those with a perceived clearance
#: The names the sample run declares to RunLog (limits and compute parts: RunLog's defaults).
NAMES = {"constraint_names": TERMS, "obstacle_names": OBSTACLES, "perceived_names": PERCEIVED}
#: A Panda-like chain of 8 points (m) with two zero-length segments, as RobotModel.joint_points gives.
CHAIN = np.array(
    [[0, 0, 0.333], [0, 0, 0.333], [-0.22, 0, 0.56], [-0.17, 0, 0.61], [0.22, 0, 0.70], [0.22, 0, 0.70],
     [0.31, 0, 0.70], [0.31, 0, 0.59]]
)  # fmt: skip
SCENE_OBSTACLES = (
    WallConstraint("wall", [0.0, 1.0, 0.0], 0.4, kappa=1.0, delta=0.05, zeta=0.15),
    SphereConstraint("box.1", [0.5, 0.2, 0.5], 0.1, kappa=1.0, delta=0.05, zeta=0.15),
    CylinderConstraint("pole", [0.4, -0.3, 0.0], [0.4, -0.3, 1.2], 0.08, kappa=1.0, delta=0.05, zeta=0.15),
)


def stamp(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def finite_only(values: Mapping[str, float | None]) -> dict[str, float]:
    """What the writer keeps of a map: the entries that are finite numbers (None, NaN, ±inf left out)."""
    return {k: float(v) for k, v in values.items() if v is not None and math.isfinite(v)}


@dataclass
class Sample:
    """What a sample run wrote: the expected decoded messages by topic, in time order."""

    expected: dict[str, list[dict]] = field(
        default_factory=lambda: {
            "/robot/joint_state": [],
            "/erg/state": [],
            "/constraints/clearance": [],
            "/events": [],
            "/scene": [],
            "/tf": [],
        }
    )


def read_back(message, t: float) -> dict:
    """A built Foxglove message as read_log gives it: its JSON form and the log time t (s)."""
    return {**decoded(message), "t": round(t * 1e9) / 1e9}


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A random 3×3 rotation matrix (orthonormal, determinant 1)."""
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    if np.linalg.det(rotation) < 0:
        rotation[:, 0] *= -1
    return rotation


def write_sample(log: RunLog, ticks: int = 300, seed: int = 0, nonfinite: bool = False) -> Sample:
    """Write `ticks` control ticks (1 ms) with ERG and clearance messages every tick, and an event,
    a /scene and a /tf message every 50 ticks (20 Hz); return the messages a reader must decode.
    The log must declare :data:`NAMES`. With `nonfinite`, some numbers of the maps and scalars
    (never of the joint vectors or the 3-D messages) are NaN / ±inf / None: left out of the
    messages; event data keeps them as null."""
    rng = np.random.default_rng(seed)
    sample = Sample()
    exp = sample.expected
    for i in range(ticks):
        t = i * 1e-3
        q, dq, tau_cmd, tau_applied = (rng.normal(size=7) for _ in range(4))
        log.joint_state(t, q, dq.tolist(), tau_cmd, tau_applied)
        exp["/robot/joint_state"].append(
            {
                "t": t,
                "q": q.tolist(),
                "dq": dq.tolist(),
                "tau_cmd": tau_cmd.tolist(),
                "tau_applied": tau_applied.tolist(),
                "q_measured": [],
                "dq_measured": [],
            }
        )

        q_r, q_v, rho_att, rho_rep = (rng.normal(size=7) for _ in range(4))
        terms = {name: float(rng.normal()) for name in TERMS}
        if nonfinite and i % 5 == 1:
            terms = dict.fromkeys(TERMS, -np.inf)  # the prediction diverged
        if nonfinite and i % 5 == 2:
            terms["terminal_energy"] = np.nan
        delta = max(min(terms.values()), 0.0)
        compute = {"nf": float(rng.uniform()), "dsm": float(rng.uniform()), "total": float(rng.uniform())}
        step_fraction = 0.5
        if nonfinite and i % 11 == 4:
            delta, step_fraction, compute["dsm"] = np.inf, np.nan, np.inf
        log.erg_state(t, q_r, q_v, np.float64(delta), terms, rho_att, rho_rep, compute, step_fraction, np.int64(i % 4))
        erg = {"t": t, "q_r": q_r.tolist(), "q_v": q_v.tolist()}
        erg |= finite_only({"delta": delta})
        erg |= {
            "delta_terms": finite_only(terms),
            "rho_att": rho_att.tolist(),
            "rho_rep": rho_rep.tolist(),
            "compute_ms": finite_only(compute),
        }
        erg |= finite_only({"step_fraction": step_fraction})
        erg["predictions"] = i % 4
        exp["/erg/state"].append(erg)

        obstacles = {
            name: {"clearance": float(rng.normal()), "mesh_clearance": float(rng.normal())} for name in OBSTACLES
        }
        for name in PERCEIVED:
            obstacles[name]["perceived_clearance"] = float(rng.normal())
        if nonfinite and i % 3 == 0:
            obstacles["wall"]["mesh_clearance"] = None
            obstacles["box.1"]["clearance"] = np.nan
            obstacles["box.1"]["perceived_clearance"] = -np.inf
        limits = {"torque": float(rng.normal()), "joint_position": float(rng.normal())}
        if nonfinite and i % 4 == 0:
            limits["joint_velocity"] = np.inf
        log.clearance(t, obstacles, limits)
        exp["/constraints/clearance"].append(
            {
                "t": t,
                "obstacles": {name: finite_only(v) for name, v in obstacles.items()},
                "limits": finite_only(limits),
            }
        )

        if i % 50 == 0:
            level = ("info", "warning", "error", "debug")[(i // 50) % 4]
            data = {"joint": np.int64(3), "value": np.float64(88.5), "limit": 87.0, "where": [1, 2.5]}
            if nonfinite:
                data["worst"] = np.inf
            log.event(t, "reflex", f"torque joint 3: 88.5 beyond 87 Nm at t={t:.3f} s", level=level, data=data)
            exp["/events"].append(
                {
                    "timestamp": stamp(t),
                    "level": {"debug": 1, "info": 2, "warning": 3, "error": 4}[level],
                    "message": f"torque joint 3: 88.5 beyond 87 Nm at t={t:.3f} s",
                    "name": "reflex",
                    "file": "",
                    "line": 0,
                    "t": round(t * 1e9) / 1e9,  # from the log time
                    "kind": "reflex",
                    "data": {"joint": 3, "value": 88.5, "limit": 87.0, "where": [1, 2.5]}
                    | ({"worst": None} if nonfinite else {}),
                }
            )
            points = CHAIN + rng.normal(scale=0.01, size=CHAIN.shape)
            message = scene_update(t, points, SCENE_OBSTACLES, influence=i % 100 == 0)
            log.scene(t, message)
            exp["/scene"].append(read_back(message, t))
            placements = []
            for k, point in enumerate(points):
                pose = np.eye(4)
                pose[:3, :3] = random_rotation(rng)
                pose[:3, 3] = point
                placements.append((f"link{k}", pose))
            message = frame_transforms(t, placements)
            log.transforms(t, message)
            exp["/tf"].append(read_back(message, t))
    return sample
