"""A randomized campaign of the robot's own limits: does any motion pass a Franka limit?

The static campaign (:mod:`ergsim.campaign`) asks whether obstacles are ever reached; this one
asks the same of the limits a Franka reflex watches — the commanded torque, the joint range,
the joint speeds and the end-effector speeds — where there is no obstacle at all. Each case is
drawn from its seed alone (so any case can be re-run from it), of one of two shapes:

``near_limit``
    a reference with one joint ``j`` at, inside or beyond its range: q_r,j = limit ± an offset
    uniform in [−0.1, +0.3] rad (negative: inside the range, positive: beyond it), the other
    joints q_0 ± 0.5 rad (clipped 0.25 rad inside their range); the ERG must stop short of the
    limit (at its static margin δ) without the arm passing it.
``fast_move``
    a long fast move across the workspace: start and target uniformly inside the range (0.25 rad
    in from the limits) and 2.5 to 4.5 rad apart in joint space.

Every case carries a random payload (mass 0–3 kg, its centre up to 3 cm off the flange's axis
and 0–10 cm along it, radius 5 cm), PD gains within the range Franka's users run — the paper's
in a third of the scenes (where users start), otherwise each K_P the paper's times one common
factor s, log-uniform in [0.3, 2.5], and each K_D the paper's times √s and a factor in
[0.7, 1.5] (about the paper's damping ratios) — and an ERG rate of 100 Hz or 1 kHz, with the
paper's limits and ERG parameters otherwise. (Stiffer gains need more damping than the paper's
ratios give: with s ≈ 4.5 and these ratios the identified plant's torque interface — its 1 ms
delay and 100 Hz filter — makes PD + g itself unstable, which no reference governor can mend;
libfranka's joint impedance example, K_P = 600 Nm/rad, pairs it with K_D = 50 Nm s/rad.)

Each case runs with each terminal set compared (``paper``: ``[energy]``; ``default``: ergsim's
set, which adds the joint-range, speed and torque terminal sets,
:mod:`ergsim.erg.constraints.terminal_limits`),
on a plant (``ideal``, or ``panda_identified`` with the documented tightening). Per run: every
limit's largest excess on the true state (:data:`LIMIT_TOLERANCES` decides what counts), the
reflexes, and the time to reach the reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import ergsim
from ergsim import files
from ergsim.campaign import TERMINAL_SETS, paired_sentence, paired_time_cost
from ergsim.robot.limits import PandaLimits
from ergsim.scenario import scenario_from_document
from ergsim.sweep.cases import Case as SweepCase
from ergsim.sweep.results import make_row
from ergsim.sweep.runner import RunOptions
from ergsim.sweep.runner import run_case as run_sweep_case
from ergsim.tables import markdown_lines

#: The plants compared: name -> the scenario's ``plant`` section (None: the ideal plant).
PLANTS: dict[str, dict | None] = {"ideal": None, "identified": {"preset": "panda_identified"}}
#: An excess over a limit larger than this counts (the limit's unit): Nm, rad, rad/s, m/s, rad/s.
LIMIT_TOLERANCES = {
    "torque": 1e-3,
    "joint_position": 1e-4,
    "joint_velocity": 1e-4,
    "ee_linear_velocity": 1e-4,
    "ee_angular_velocity": 1e-4,
}
SHAPES = ("near_limit", "fast_move")
DURATION = 5.0  # s per case
STEP_TIME = 0.1  # s: q_r jumps from the start to the target
PAPER_KP = (120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0)  # Nm/rad
PAPER_KD = (8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0)  # Nm s/rad
PAPER_GAINS_SHARE = 1.0 / 3.0  # of the scenes run with the paper's gains
Q0 = (0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854)  # rad
#: The units of the limits' excesses, for the table's headers.
LIMIT_UNITS = {
    "torque": "Nm",
    "joint_position": "rad",
    "joint_velocity": "rad/s",
    "ee_linear_velocity": "m/s",
    "ee_angular_velocity": "rad/s",
}


@dataclass(frozen=True)
class Case:
    """One random limits scene. Angles in rad, gains in Nm/rad and Nm s/rad, masses in kg,
    lengths in m, the ERG rate in Hz. ``joint`` (1-based) and ``offset`` (rad, positive beyond
    the range) describe a ``near_limit`` case's reference; 0 and 0.0 for a ``fast_move``."""

    seed: int
    shape: str
    start: tuple[float, ...]
    target: tuple[float, ...]
    kp: tuple[float, ...]
    kd: tuple[float, ...]
    payload_mass: float
    payload_com: tuple[float, float, float]
    erg_rate: float
    joint: int = 0
    offset: float = 0.0

    def scenario(
        self, terminal: Sequence[str], plant: str = "ideal", name: str | None = None, includes: Sequence[str] = ()
    ) -> dict:
        """The scenario document of this case with the terminal sets ``terminal`` on the plant
        named ``plant`` (a key of :data:`PLANTS`); ``includes`` (absolute paths) are merged after
        the paper's configuration (e.g. the ERG's tightening for the identified plant)."""
        document = {
            "name": name or f"limits_{self.seed}",
            "description": f"Limits campaign case {self.seed} ({self.shape}): ergsim campaign --kind limits "
            f"--case {self.seed}",
            "include": [str(files.CONFIGS / "erg_paper.yaml"), *includes]
            if includes
            else str(files.CONFIGS / "erg_paper.yaml"),
            "duration": DURATION,
            "seed": self.seed,
            "rates": {"control": 1000.0, "erg": self.erg_rate},
            "robot": {
                "q0": list(self.start),
                "link_radii": "panda",
                "kp": list(self.kp),
                "kd": list(self.kd),
                "payload": {"mass": self.payload_mass, "com": list(self.payload_com), "radius": 0.05},
            },
            "erg": {"terminal": list(terminal)},
            "reference": {"joint_steps": [{"t": STEP_TIME, "q": list(self.target)}]},
        }
        if PLANTS[plant] is not None:
            document["plant"] = dict(PLANTS[plant])
        return document


def generate(seed: int) -> Case:
    """The case of ``seed`` (deterministic)."""
    rng = np.random.default_rng(seed)
    limits = PandaLimits()
    low, high = limits.q_min + 0.25, limits.q_max - 0.25
    shape = SHAPES[int(rng.integers(len(SHAPES)))]
    joint, offset = 0, 0.0
    if shape == "near_limit":
        start = np.clip(np.array(Q0) + rng.uniform(-0.5, 0.5, 7), low, high)
        target = np.clip(np.array(Q0) + rng.uniform(-0.5, 0.5, 7), low, high)
        j = int(rng.integers(7))
        offset = float(rng.uniform(-0.1, 0.3))
        if rng.uniform() < 0.5:
            target[j] = limits.q_min[j] - offset
        else:
            target[j] = limits.q_max[j] + offset
        joint = j + 1
    else:
        while True:
            start = rng.uniform(low, high)
            target = rng.uniform(low, high)
            if 2.5 <= np.linalg.norm(target - start) <= 4.5:
                break
    if rng.uniform() < PAPER_GAINS_SHARE:
        kp, kd = np.array(PAPER_KP), np.array(PAPER_KD)
    else:
        scale = float(np.exp(rng.uniform(np.log(0.3), np.log(2.5))))  # log-uniform in [0.3, 2.5]
        kp = np.array(PAPER_KP) * scale
        kd = np.array(PAPER_KD) * math.sqrt(scale) * rng.uniform(0.7, 1.5, 7)
    mass = float(rng.uniform(0.0, 3.0))
    com = (float(rng.uniform(-0.03, 0.03)), float(rng.uniform(-0.03, 0.03)), float(rng.uniform(0.0, 0.1)))
    return Case(
        seed=seed,
        shape=shape,
        start=tuple(round(float(v), 6) for v in start),
        target=tuple(round(float(v), 6) for v in target),
        kp=tuple(round(float(v), 3) for v in kp),
        kd=tuple(round(float(v), 3) for v in kd),
        payload_mass=round(mass, 4),
        payload_com=tuple(round(v, 4) for v in com),
        erg_rate=float(rng.choice([100.0, 1000.0])),
        joint=joint,
        offset=round(offset, 4),
    )


Job = tuple[int, str, str]
"""A limits-campaign run: (seed, terminal set, plant)."""


def jobs(seeds: Sequence[int], terminals: Sequence[str], plants: Sequence[str] = ("ideal",)) -> list[Job]:
    """Every run of a campaign, in its order: seed after seed, each plant, each terminal set."""
    return [(seed, terminal, plant) for seed in seeds for plant in plants for terminal in terminals]


def sweep_cases(
    seeds: Sequence[int],
    terminals: Sequence[str],
    plants: Sequence[str] = ("ideal",),
    overrides: Sequence[str] = (),
    includes: Sequence[str] = (),
) -> list:
    """The campaign as a sweep: one :class:`ergsim.sweep.cases.Case` per run, each scene's
    scenario validated (the scene's parameters are the row's parameter columns), with
    ``includes`` (configuration files, absolute paths) merged into every one and ``overrides``
    (``--set``, e.g. the ERG's tightening or a plant effect) applied to every one."""

    cases = []
    scenes: dict[int, Case] = {}
    for index, (seed, terminal, plant) in enumerate(jobs(seeds, terminals, plants)):
        scene = scenes.setdefault(seed, generate(seed))
        name = f"limits_{seed}_{terminal}_{plant}"
        document = scene.scenario(TERMINAL_SETS[terminal], plant, name, includes)
        source = f"<limits campaign case {seed}, {terminal}, {plant}>"
        resolved = scenario_from_document(document, source, overrides).resolved
        params = {
            "seed": seed,
            "terminal": terminal,
            "plant": plant,
            "shape": scene.shape,
            "joint": scene.joint,
            "offset": scene.offset,
            "erg_rate": scene.erg_rate,
            "payload_mass": scene.payload_mass,
            "gain_scale": scene.kp[0] / PAPER_KP[0],
        }
        cases.append(SweepCase(index, name, params, resolved, source))
    return cases


def derive(case, row: dict) -> dict:
    """The campaign's columns of a run's row: the limits exceeded beyond their tolerance
    (comma-separated, :data:`LIMIT_TOLERANCES`) and the number of reflexes."""
    exceeded = [limit for limit, tolerance in LIMIT_TOLERANCES.items() if row[f"max_violation.{limit}"] > tolerance]
    reflexes = [kind for kind in (row.get("reflexes") or "").split(",") if kind]
    return {"limits_exceeded": ",".join(exceeded), "reflex_count": len(reflexes)}


def run_case(seed: int, terminal: str, plant: str = "ideal") -> dict:
    """Run the case of ``seed`` with the terminal set named ``terminal`` (``paper`` or
    ``default``) on ``plant`` here; return its row (as a campaign writes it)."""
    (case,) = sweep_cases([seed], [terminal], [plant])
    result = run_sweep_case(case, RunOptions(logs="none"))
    if result.row.get("status") != "failed":
        result.row.update(derive(case, result.row))
    return make_row(case, result)


def failures(results: Sequence[dict]) -> list[str]:
    """Why a limits campaign fails (exit 1), for the runs with the default terminal set (the
    paper's set is compared, not judged): one message per run that exceeded a limit beyond its
    tolerance or tripped a reflex, and per run that did not complete."""
    messages = []
    for result in results:
        if result["terminal"] != "default":
            continue
        where = f"seed {result['seed']} ({result['plant']} plant, default set)"
        if result.get("status") != "completed":
            why = result.get("error") or "no error recorded"
            messages.append(f"FAILED: {where}: {result.get('status')}: {why}")
            continue
        for limit, tolerance in LIMIT_TOLERANCES.items():
            excess = result.get(f"max_violation.{limit}") or 0.0
            if excess > tolerance:
                messages.append(f"LIMIT: {where}: {limit} exceeded by {excess:.4g}")
        if result.get("reflex_count"):
            messages.append(f"REFLEX: {where}: {result['reflex_count']} reflex(es)")
    return messages


def table(results: Sequence[dict], by: Sequence[str] = ("plant", "terminal")) -> list[dict]:
    """Per group of ``by``'s columns (plant and terminal set; ``ergsim compare``: the method): runs,
    and per limit the runs exceeding it beyond its tolerance and the worst excess; runs with
    reflexes; time to reach."""
    rows = []
    for key in dict.fromkeys(tuple(r[column] for column in by) for r in results):
        every = [r for r in results if tuple(r[column] for column in by) == key]
        runs = [r for r in every if r.get("status") == "completed" or r.get("status") == "halted_by_reflex"]
        reached = [r["time_to_reach_s"] for r in runs if r.get("time_to_reach_s") is not None]
        row: dict = dict(zip(by, key, strict=True))
        if "terminal" in row:
            row["sets"] = "+".join(TERMINAL_SETS[row["terminal"]])
        row |= {
            "runs": len(runs),
            "failed": sum(r.get("status") not in ("completed", "halted_by_reflex") for r in every),
            "reflex_runs": sum(bool(r.get("reflex_count")) for r in runs),
            "reflexes": sum(r.get("reflex_count") or 0 for r in runs),
            "reached": len(reached),
            "median_time_to_reach_s": float(np.median(reached)) if reached else math.nan,
            "p90_time_to_reach_s": float(np.percentile(reached, 90)) if reached else math.nan,
        }
        for limit, tolerance in LIMIT_TOLERANCES.items():
            excesses = [r.get(f"max_violation.{limit}") or 0.0 for r in runs]
            row[f"{limit}_runs"] = sum(e > tolerance for e in excesses)
            row[f"{limit}_worst"] = max(excesses, default=0.0)
        rows.append(row)
    return rows


def manifest(scenes: int, seed: int, includes: Sequence[str], overrides: Sequence[str]) -> dict:
    """The limits campaign's ``sweep.json``: its scenes, what was merged in, axes and metrics."""
    return {
        "name": "campaign",
        "description": f"limits campaign: {scenes} random scenes from seed {seed}",
        "kind": "limits",
        "scenes": scenes,
        "first_seed": seed,
        "includes": list(includes),
        "overrides": list(overrides),
        "ergsim": ergsim.__version__,
        "axes": ["shape", "terminal", "plant", "erg_rate", "gain_scale", "payload_mass", "seed"],
        "metrics": [f"max_violation.{limit}" for limit in LIMIT_TOLERANCES] + ["time_to_reach_s"],
    }


#: The headers of :func:`limit_cells`, after a table's group columns.
LIMIT_HEADERS = (
    "runs",
    *(f"{name} > {tolerance:g} (runs, worst {LIMIT_UNITS[name]})" for name, tolerance in LIMIT_TOLERANCES.items()),
    "runs with reflexes (reflexes)",
    "reached",
    "time to reach, median / p90 (s)",
    "failed",
)


def limit_cells(row: dict) -> tuple:
    """The cells of one :func:`table` row under :data:`LIMIT_HEADERS`."""
    return (
        row["runs"],
        *(f"{row[f'{name}_runs']} ({row[f'{name}_worst']:.4g})" for name in LIMIT_TOLERANCES),
        f"{row['reflex_runs']} ({row['reflexes']})",
        row["reached"],
        f"{row['median_time_to_reach_s']:.2f} / {row['p90_time_to_reach_s']:.2f}",
        row["failed"],
    )


def markdown(
    rows: list[dict], scenes: int, seed: int, results: Sequence[dict], terminals: Sequence[str], plants: Sequence[str]
) -> str:
    """The limits campaign's ``table.md``: :func:`table`'s rows, then, with both terminal sets,
    the paired time cost per plant."""
    columns = ["plant", "terminal set", *LIMIT_HEADERS]
    cells = [(row["plant"], row["sets"], *limit_cells(row)) for row in rows]
    lines = [f"Limits campaign: {scenes} scenes from seed {seed}.", "", *markdown_lines(columns, cells)]
    if len(terminals) == 2:
        for plant in plants:
            pair = paired_time_cost(results, group=("plant", plant))
            if pair["scenes"]:
                lines += ["", paired_sentence(f"{plant} plant", pair)]
    return "\n".join(lines)


def case_documents(
    case_seed: int, terminals: Sequence[str], plants: Sequence[str], includes: Sequence[str], output: Path
) -> dict[Path, dict]:
    """The scenario documents of one limits case (``--case``), by the file each goes to in
    ``output``: one per plant and terminal set (written by :func:`ergsim.campaign.write_case_files`)."""
    case = generate(case_seed)
    documents = {}
    for terminal, plant in ((t, p) for p in plants for t in terminals):
        name = f"limits_case_{case_seed}_{terminal}_{plant}"
        documents[output / f"{name}.yaml"] = case.scenario(TERMINAL_SETS[terminal], plant, name, includes)
    return documents
