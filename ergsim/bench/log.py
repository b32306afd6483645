"""What writing the log costs per tick (``ergsim bench --log``): medians, side by side, never asserted.

Two measurements in one run:

- :func:`encoding_costs`: the wall time of writing one message of each channel, in the format of
  this version (:class:`~ergsim.log.RunLog`: protobuf through foxglove-sdk's Rust MCAP writer),
  with the compiled block and encoders (``ergsim._native``) and with the Python path alone, and
  in the older one (a JSON object encoded by Python's ``json`` and added to the Python
  ``mcap`` writer, as ergsim's writer did before: the same steps, reproduced here as the
  baseline), for messages of Exp. 6's shape (7 joints, 8 DSM terms, 3 perceived obstacles);
- :func:`run_costs`: the log's observers timed in a real run (the scenario's loop with its log
  written to a temporary folder), with and without the compiled path: per control tick, the
  joint state alone and everything the log costs (every channel, the 3-D scene built and
  written), amortised over the control ticks.
"""

from __future__ import annotations

import io
import json
import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from ergsim.build import build_world, plant_for
from ergsim.log import RunLog
from ergsim.log.scene import scene_update, transforms
from ergsim.observers import Measure, SceneSampler
from ergsim.simulation import run_episode

#: Rounds of the micro-benchmark, each path in turn.
ROUNDS = 3
#: The shape of Exp. 6's messages.
JOINTS = 7
TERMS = ("torque", "joint_position", "joint_velocity", "ee_velocity", "terminal_energy", "head", "upper", "lower")
OBSTACLES = ("head", "upper", "lower")


def _median_us(call: Callable[[int], object], repeats: int) -> float:
    times = np.empty(repeats)
    clock = time.perf_counter_ns
    for i in range(repeats):
        start = clock()
        call(i)
        times[i] = clock() - start
    return float(np.median(times)) / 1e3


@dataclass
class Costs:
    """Median µs per message, by channel, for each format: this one with the compiled path
    (``protobuf``) and with the Python path alone (``python``), and the older JSON one."""

    protobuf: dict[str, float] = field(default_factory=dict)
    python: dict[str, float] = field(default_factory=dict)
    json: dict[str, float] = field(default_factory=dict)


class _OldJson:
    """The older writer's steps for one message: a dict of Python floats with Foxglove's time
    stamp, JSON-encoded (compact, no NaN), added to the Python mcap writer (zstd chunks)."""

    def __init__(self) -> None:

        self.encode = json.JSONEncoder(separators=(",", ":"), allow_nan=False, ensure_ascii=False).encode
        self.writer = Writer(io.BytesIO(), chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self.writer.start(profile="", library="ergsim")
        schema = self.writer.register_schema("x", "jsonschema", b"{}")
        self.channel = self.writer.register_channel("/x", "json", schema)

    @staticmethod
    def _floats(value) -> list[float]:
        array = np.asarray(value, dtype=float)
        if array.ndim != 1:
            raise ValueError("not 1-D")
        return array.tolist()

    def write(self, t: float, body: dict) -> None:
        t = float(t)
        ns = round(t * 1e9)
        sec, nsec = divmod(ns, 1_000_000_000)
        message = {"timestamp": {"sec": sec, "nsec": nsec}, "t": t, **body}
        self.writer.add_message(self.channel, ns, self.encode(message).encode(), ns)


def _this_format(log: RunLog, repeats: int, vectors, terms, compute, obstacles, limits, frames, rows) -> dict:
    """Median µs per message of each channel written to ``log``."""
    q, dq, tau = vectors
    erg_repeats = max(1, repeats // 4)

    def queued_block(i: int) -> None:  # ten 1 kHz ticks and the block written at the ERG tick
        for k in range(10):
            log.queue_joint_state((10 * i + k) * 1e-3 + 100.0, q, dq, tau, tau)
        log.write_queued()

    return {
        "joint_state": _median_us(lambda i: log.joint_state(i * 1e-3, q, dq, tau, tau), repeats),
        "joint_state_queued": _median_us(queued_block, max(1, repeats // 10)) / 10,
        "erg_state": _median_us(
            lambda i: log.erg_state(i * 1e-2 + 1e3, q, q, 0.5, terms, dq, dq, compute, 1.0, 3), erg_repeats
        ),
        "clearance": _median_us(lambda i: log.clearance(i * 1e-2 + 1e3, obstacles, limits), erg_repeats),
        "tf": _median_us(lambda i: log.transforms(i * 1e-2 + 1e3, transforms(i * 1e-2, frames, rows)), erg_repeats),
    }


def _older_format(repeats: int, vectors, terms, compute, obstacles, limits) -> dict[str, float]:
    """Median µs per message of the older format's joint state, ERG state and clearance."""
    q, dq, tau = vectors
    erg_repeats = max(1, repeats // 4)
    old = _OldJson()
    floats = old._floats
    medians: dict[str, float] = {}
    medians["joint_state"] = _median_us(
        lambda i: old.write(
            i * 1e-3, {"q": floats(q), "dq": floats(dq), "tau_cmd": floats(tau), "tau_applied": floats(tau)}
        ),
        repeats,
    )
    medians["erg_state"] = _median_us(
        lambda i: old.write(
            i * 1e-2,
            {
                "q_r": floats(q),
                "q_v": floats(q),
                "delta": 0.5,
                "delta_terms": {k: float(v) for k, v in terms.items() if math.isfinite(v)},
                "rho_att": floats(dq),
                "rho_rep": floats(dq),
                "compute_ms": {k: float(v) for k, v in compute.items()},
                "step_fraction": 1.0,
                "predictions": 3,
            },
        ),
        erg_repeats,
    )
    medians["clearance"] = _median_us(
        lambda i: old.write(
            i * 1e-2,
            {
                "obstacles": {n: {k: float(v) for k, v in e.items()} for n, e in obstacles.items()},
                "limits": {k: float(v) for k, v in limits.items()},
            },
        ),
        erg_repeats,
    )
    return medians


def encoding_costs(repeats: int = 20_000) -> Costs:
    """Median wall time (µs) of writing one joint state, ERG state and clearance message, and one
    /tf of 10 frames: this format through the compiled path and the Python one, and the older
    format; the three measured in turn :data:`ROUNDS` times, the median of the rounds."""

    rng = np.random.default_rng(0)
    q, dq, tau = rng.normal(size=JOINTS), rng.normal(size=JOINTS), rng.normal(size=JOINTS)
    terms = {name: float(v) for name, v in zip(TERMS, rng.normal(size=len(TERMS)), strict=True)}
    compute = {"nf": 0.1, "prediction": 0.3, "margins": 0.0, "dsm": 0.3, "safeguard": 0.0, "total": 0.5}
    obstacles = {
        name: {"clearance": float(c), "mesh_clearance": float(c) - 0.02, "perceived_clearance": float(c) + 0.01}
        for name, c in zip(OBSTACLES, rng.uniform(0.1, 0.5, len(OBSTACLES)), strict=True)
    }
    limits = {"joint_position": 0.5, "joint_velocity": 1.2, "torque": 40.0}
    frames = [f"panda_link{i}" for i in range(9)] + ["payload"]
    rows = np.tile([0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0], (len(frames), 1))
    costs = Costs()
    # The three in turn, ROUNDS times each (a shared machine's load drifts): the median of the rounds.
    rounds: dict[bool, list[dict[str, float]]] = {True: [], False: []}
    rounds_old: list[dict[str, float]] = []
    for _ in range(ROUNDS):
        for compiled in (True, False):
            with tempfile.TemporaryDirectory(prefix="ergsim-bench-") as folder:
                log = RunLog(
                    Path(folder) / "bench.mcap",
                    "bench",
                    "",
                    None,
                    {},
                    constraint_names=TERMS,
                    obstacle_names=OBSTACLES,
                    perceived_names=OBSTACLES,
                    compiled=compiled,
                )
                vectors = (q, dq, tau)
                each = _this_format(log, repeats // ROUNDS, vectors, terms, compute, obstacles, limits, frames, rows)
                rounds[compiled].append(each)
                log.close("completed")
        rounds_old.append(_older_format(repeats // ROUNDS, (q, dq, tau), terms, compute, obstacles, limits))
    for compiled, medians in ((True, costs.protobuf), (False, costs.python)):
        medians.update({name: float(np.median([r[name] for r in rounds[compiled]])) for name in rounds[compiled][0]})
    costs.json.update({name: float(np.median([r[name] for r in rounds_old])) for name in rounds_old[0]})
    return costs


@dataclass
class RunCosts:
    """The log's writes timed in one run: each RunLog method's call times (µs), the control ticks
    run, and the medians of building the 3-D messages the scene sampler writes (µs)."""

    scenario: str
    calls_us: dict[str, np.ndarray]
    control_ticks: int
    build_us: dict[str, float]
    sim_time: float

    def median(self, method: str) -> float:
        values = self.calls_us.get(method)
        return float(np.median(values)) if values is not None and values.size else float("nan")

    @property
    def amortised_median_us(self) -> float:
        """Σ over the methods of calls × median call time, over the control ticks: what every
        channel costs per 1 kHz tick, robust to the process being preempted."""
        total = sum(values.size * float(np.median(values)) for values in self.calls_us.values() if values.size)
        return total / max(self.control_ticks, 1)

    @property
    def amortised_mean_us(self) -> float:
        """The whole time spent writing, over the control ticks (with preemptions and the chunks'
        compression, which happens inside a write)."""
        return sum(float(values.sum()) for values in self.calls_us.values()) / max(self.control_ticks, 1)


class _TimedLog:
    """A RunLog whose writes are timed, by method."""

    METHODS = (
        "queue_joint_state",
        "joint_state",
        "erg_state",
        "clearance",
        "event",
        "scene",
        "robot",
        "body",
        "transforms",
    )

    def __init__(self, log) -> None:
        self.log = log
        self.calls: dict[str, list[float]] = {name: [] for name in self.METHODS}
        for name in self.METHODS:
            setattr(self, name, self._timed(getattr(log, name), self.calls[name]))

    @staticmethod
    def _timed(write: Callable, spent: list[float]) -> Callable:
        clock = time.perf_counter_ns

        def call(*args, **kwargs):
            start = clock()
            write(*args, **kwargs)
            spent.append((clock() - start) / 1e3)

        return call


def run_costs(scenario, duration: float, repeats: int = 2000, compiled: bool = True) -> RunCosts:
    """Run ``scenario`` for ``duration`` s with its log (written to a temporary folder, through the
    compiled path or, ``compiled=False``, the Python one), timing every write of the log; and time
    building the scene sampler's /tf and /scene messages at q0."""

    world = build_world(scenario)
    episode = world.start()
    with tempfile.TemporaryDirectory(prefix="ergsim-bench-") as folder:
        log = RunLog(
            Path(folder) / "bench.mcap",
            scenario.name,
            "",
            None,
            {},
            constraint_names=episode.governor.term_names if episode.governor is not None else (),
            obstacle_names=[o.name for o in episode.true_obstacles],
            perceived_names=list(episode.perceived),
            compiled=compiled,
        )
        timed = _TimedLog(log)
        with plant_for(episode, mesh=True) as (plant, mesh):
            run_episode(episode, plant, mesh, log=timed, duration=duration)
            sim_time = plant.t
        log.close("completed")
    calls = {name: np.array(values) for name, values in timed.calls.items()}

    sampler = SceneSampler(None, Measure(world.robot, episode.true_obstacles, episode.perceived), [], 1)
    q0 = np.asarray(scenario.robot.q0, dtype=float)
    names = sampler._frame_names
    points = sampler.measure.data.body_points(q0)
    build = {
        "tf": _median_us(lambda i: transforms(0.0, names, sampler._placements(q0)), repeats),
        "scene": _median_us(lambda i: scene_update(0.0, points, episode.true_obstacles), max(1, repeats // 10)),
    }
    return RunCosts(scenario.name, calls, calls["queue_joint_state"].size, build, sim_time)
