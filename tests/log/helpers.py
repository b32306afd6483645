"""Helpers of the log tests: a sample run written with RunLog and the messages it must read back as."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ergsim.log import RunLog

FOXGLOVE_SCHEMAS = Path(__file__).resolve().parents[2].parent / "shared" / "foxglove-schemas"

VERSIONS = {"ergsim": "0.1.0", "pinocchio": "3.1.0", "pybullet": "3.2.6"}
RESOLVED_YAML = "name: sample\nrobot: {payload: 2.5}\nerg: {eta: 0.05}\n"
SOURCE_YAML = b"# the original file\nname: sample\nerg:\n  eta: 0.05\n"
TERMS = ("torque", "joint_position", "joint_velocity", "terminal_energy")
OBSTACLES = ("wall", "box.1")  # a name with a dot on purpose


def stamp(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def null(x: float) -> float | None:
    return x if math.isfinite(x) else None


@dataclass
class Sample:
    """What a sample run wrote: the expected decoded messages by topic, in time order."""

    expected: dict[str, list[dict]] = field(
        default_factory=lambda: {
            "/robot/joint_state": [],
            "/erg/state": [],
            "/constraints/clearance": [],
            "/events": [],
        }
    )


def write_sample(log: RunLog, ticks: int = 300, seed: int = 0, nonfinite: bool = False) -> Sample:
    """Write `ticks` control ticks (1 ms) with ERG and clearance messages every tick and an event
    every 50 ticks; return the messages a reader must decode. With `nonfinite`, some values are
    NaN / ±inf / None."""
    rng = np.random.default_rng(seed)
    sample = Sample()
    exp = sample.expected
    for i in range(ticks):
        t = i * 1e-3
        q, dq, tau_cmd, tau_applied = (rng.normal(size=7) for _ in range(4))
        if nonfinite and i % 7 == 3:
            q[1] = np.nan
            tau_cmd[6] = np.inf
            dq[0] = -np.inf
        log.joint_state(t, q, dq.tolist(), tau_cmd, tau_applied)
        exp["/robot/joint_state"].append(
            {
                "timestamp": stamp(t),
                "t": t,
                "q": [null(v) for v in q.tolist()],
                "dq": [null(v) for v in dq.tolist()],
                "tau_cmd": [null(v) for v in tau_cmd.tolist()],
                "tau_applied": tau_applied.tolist(),
            }
        )

        q_r, q_v, rho_att, rho_rep = (rng.normal(size=7) for _ in range(4))
        terms = {name: float(rng.normal()) for name in TERMS}
        if nonfinite and i % 5 == 1:
            terms = dict.fromkeys(TERMS, -np.inf)
        delta = max(min(terms.values()), 0.0)
        compute = {"nf": float(rng.uniform()), "dsm": float(rng.uniform()), "total": float(rng.uniform())}
        log.erg_state(t, q_r, q_v, np.float64(delta), terms, rho_att, rho_rep, compute, 0.5, np.int64(i % 4))
        exp["/erg/state"].append(
            {
                "timestamp": stamp(t),
                "t": t,
                "q_r": q_r.tolist(),
                "q_v": q_v.tolist(),
                "delta": delta,
                "delta_terms": {k: null(v) for k, v in terms.items()},
                "rho_att": rho_att.tolist(),
                "rho_rep": rho_rep.tolist(),
                "compute_ms": compute,
                "step_fraction": 0.5,
                "predictions": i % 4,
            }
        )

        obstacles = {
            name: {"clearance": float(rng.normal()), "mesh_clearance": float(rng.normal())} for name in OBSTACLES
        }
        if nonfinite and i % 3 == 0:
            obstacles["wall"]["mesh_clearance"] = None
            obstacles["box.1"]["clearance"] = np.nan
        limits = {"torque": float(rng.normal()), "joint_position": float(rng.normal())}
        log.clearance(t, obstacles, limits)
        exp["/constraints/clearance"].append(
            {
                "timestamp": stamp(t),
                "t": t,
                "obstacles": {
                    name: {
                        "clearance": null(v["clearance"] if v["clearance"] is not None else np.nan),
                        "mesh_clearance": null(v["mesh_clearance"] if v["mesh_clearance"] is not None else np.nan),
                    }
                    for name, v in obstacles.items()
                },
                "limits": limits,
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
                    "name": "ergsim",
                    "file": "",
                    "line": 0,
                    "t": t,
                    "kind": "reflex",
                    "data": {"joint": 3, "value": 88.5, "limit": 87.0, "where": [1, 2.5]}
                    | ({"worst": None} if nonfinite else {}),
                }
            )
    return sample
