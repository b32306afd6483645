"""A randomized campaign of static-obstacle scenes: are static obstacles ever violated?

Each case is drawn from its seed alone (so any case can be re-run from it):

- a start and a target configuration, uniformly inside the joint range (0.25 rad in from the
  limits), 0.6 to 2.0 rad apart;
- 1 to 3 obstacles, each of a kind drawn at random (each kind's ``sample`` in
  :mod:`ergsim.obstacles` shapes it), placed across the straight joint-space path
  between them: each on a point of the arm's links at some configuration along that path
  (so the arm must go around or stop), never containing the start (its segment clearance is
  at least δ + 2 cm) nor cutting into the robot's fixed base (:mod:`ergsim.robot.base`); where
  an obstacle covers the target's arm, the target is steady-state
  inadmissible and the ERG must settle on an approximation;
- an influence margin ζ uniform in [0.03, 0.4] m for all obstacles (δ = 0.01 m, κ = 100 for
  walls and 150 for the others, the paper's), and an ERG rate of 100 Hz or 1 kHz.

Each case runs with every terminal set compared (``[energy]``, the paper's, and
``[energy, clearance]``, ergsim's default) and every body model compared (``segments``, the
paper's, and ``capsules``, ergsim's default: ``robot.link_radii: panda`` and the payload's
sphere) on the paper's robot and ERG parameters. Per run: the largest obstacle violation and
least clearance of the ERG's own model (every 1 ms) and of PyBullet's collision meshes (at the
ERG rate), the time the
robot takes to come — and stay — within 0.02 rad of where q_v ends (the reference, or its
steady-state approximation when the reference is inadmissible), the fraction of ERG ticks with
Δ = 0, and the limit violations.

The campaign is a sweep (:mod:`ergsim.sweep`) whose cases come from the scenes: one case per
run (:func:`sweep_cases`), its row the sweep's (every summary metric) plus the campaign's own
columns over the scene's obstacles (:func:`derive`), so it runs on either executor, resumes and
writes Parquet like any sweep.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

import ergsim
from ergsim import files
from ergsim.erg.constraints import ObstacleConstraint
from ergsim.obstacles import KINDS, ObstacleKind, Placement, group
from ergsim.outputs import OutputError
from ergsim.robot import PandaDescription, PandaLimits, Payload, RobotData, RobotModel
from ergsim.robot.base import BASE_TOLERANCE, base_depth
from ergsim.robot.body import Body
from ergsim.robot.capsules import panda_link_radii
from ergsim.scenario import scenario_from_document
from ergsim.scenario.schema import TERMINAL_SETS as EVERY_TERMINAL_SET
from ergsim.sim.status import REFLEX_KINDS
from ergsim.sweep.cases import Case as SweepCase
from ergsim.sweep.results import make_row
from ergsim.sweep.runner import RunOptions
from ergsim.sweep.runner import run_case as run_sweep_case
from ergsim.tables import markdown_lines

#: The terminal sets a campaign compares, by the name used in tables and JSON lines: the paper's
#: and ergsim's default (every set, as configs/erg_paper.yaml has them).
TERMINAL_SETS = {"paper": ("energy",), "default": EVERY_TERMINAL_SET}
#: The ERG's models of the robot's body a campaign compares: name -> robot.link_radii.
MODELS = {"segments": "none", "capsules": "panda"}
#: A violation larger than this counts (m): the tolerance of the paper's wall experiments (the
#: campaigns' verdict and ``ergsim compare``'s counts).
VIOLATION_TOLERANCE = 0.0005
DURATION = 4.0  # s per case
STEP_TIME = 0.1  # s: q_r jumps from the start to the target
DELTA = 0.01  # m
#: The first line of a scenario file a campaign writes for ``--case`` (only such files are replaced).
CASE_HEADER = "# ergsim campaign case"

_KINEMATICS: RobotData | None = None


def _kinematics() -> RobotData:
    """The forward kinematics of the paper's Panda (no hand, 2.5 kg with its 5 cm sphere at the
    flange) with the covering capsules, for placing obstacles and keeping them off the start of
    either body model; one per process, since generating cases is sequential."""
    global _KINEMATICS
    if _KINEMATICS is None:
        payload = Payload(2.5, [0.0, 0.0, 0.05], radius=0.05)
        _KINEMATICS = RobotModel(PandaDescription(hand=False, payload=payload), panda_link_radii(False)).create_data()
    return _KINEMATICS


@dataclass(frozen=True)
class Case:
    """One random scene. Angles in rad, lengths in m, the ERG rate in Hz.

    ``obstacles`` maps a kind's scenario group (``walls``, ``spheres``, ``cylinders``, ``boxes``)
    to its entries, in the scenario file's format. The start keeps δ + 2 cm from every obstacle
    with the covering capsules (so with the segments too); ``target_admissible`` says whether the
    target is steady-state admissible with the capsules."""

    seed: int
    start: tuple[float, ...]
    target: tuple[float, ...]
    zeta: float
    erg_rate: float
    obstacles: dict[str, tuple[dict, ...]]
    target_admissible: bool

    @property
    def entries(self) -> list[tuple[ObstacleKind, dict]]:
        """Every obstacle entry with its kind."""
        return [(group(name), entry) for name, entries in self.obstacles.items() for entry in entries]

    def constraints(self, body: Body | None = None) -> list[ObstacleConstraint]:
        """The constraints of the case's obstacles, on ``body`` (None: the paper's segments)."""
        return [_constraint(kind, entry, body) for kind, entry in self.entries]

    def scenario(self, terminal: Sequence[str], name: str | None = None, model: str = "segments") -> dict:
        """The scenario document (the YAML format of ergsim run) of this case, with the terminal
        sets ``terminal`` and the body model ``model`` (a key of :data:`MODELS`)."""
        return {
            "name": name or f"campaign_{self.seed}",
            "description": f"Campaign case {self.seed} (ergsim campaign --case {self.seed})",
            "include": str(files.CONFIGS / "erg_paper.yaml"),
            "duration": DURATION,
            "seed": self.seed,
            "rates": {"control": 1000.0, "erg": self.erg_rate},
            "robot": {"q0": list(self.start), "link_radii": MODELS[model]},
            "erg": {"terminal": list(terminal)},
            "reference": {"joint_steps": [{"t": STEP_TIME, "q": list(self.target)}]},
            "obstacles": {name: list(entries) for name, entries in self.obstacles.items()},
        }


def _constraint(kind: ObstacleKind, entry: dict, body: Body | None = None) -> ObstacleConstraint:
    """The constraint of one of the campaign's scenario entries (η and the DSM switch at their
    defaults): the kind's scenario model built from it, as a scenario file would give it."""
    values = {key: np.array(value, dtype=float) if isinstance(value, list) else value for key, value in entry.items()}
    return kind.build(kind.spec(**values), body)


def generate(seed: int) -> Case:
    """The case of ``seed`` (deterministic). Retries internally until the start is clear."""
    rng = np.random.default_rng(seed)
    limits = PandaLimits()
    robot = _kinematics()
    kinds = [kind for kind in KINDS.values() if kind.sample is not None]
    low, high = limits.q_min + 0.25, limits.q_max - 0.25
    while True:
        start = rng.uniform(low, high)
        target = rng.uniform(low, high)
        distance = np.linalg.norm(target - start)
        if not 0.6 <= distance <= 2.0:
            target = start + (target - start) * rng.uniform(0.6, 2.0) / distance
            target = np.clip(target, low, high)
        start_points = robot.body_points(start)
        if start_points[2:8, 2].min() < 0.05:  # keep the arm above the table it stands on
            continue
        zeta = float(rng.uniform(0.03, 0.4))
        placed: dict[str, list[dict]] = {kind.group: [] for kind in kinds}
        for k in range(int(rng.integers(1, 4))):
            kind = kinds[int(rng.integers(len(kinds)))]
            entry = kind.sample(rng, f"{kind.name}{k}", _placement(rng, robot, start, target, zeta))
            if float(_constraint(kind, entry, robot.robot.body).clearance(start_points)) < DELTA + 0.02:
                continue  # it would contain (or touch) the start's capsules: drop it
            if base_depth(lambda body, kind=kind, entry=entry: _constraint(kind, entry, body)) > BASE_TOLERANCE:
                continue  # it cuts into the fixed base, which no controller can keep off: drop it
            placed[kind.group].append(entry)
        if not any(placed.values()):
            continue
        target_points = robot.body_points(target)
        obstacles = {name: tuple(entries) for name, entries in placed.items() if entries}
        case = Case(
            seed=seed,
            start=tuple(float(v) for v in start),
            target=tuple(float(v) for v in target),
            zeta=zeta,
            erg_rate=float(rng.choice([100.0, 1000.0])),
            obstacles=obstacles,
            target_admissible=True,
        )
        admissible = all(float(o.clearance(target_points)) >= DELTA for o in case.constraints(robot.robot.body))
        return dataclasses.replace(case, target_admissible=admissible)


def _placement(rng: np.random.Generator, robot: RobotData, start, target, zeta: float) -> Placement:
    """A point on the arm's forearm, wrist or hand links at a configuration along the start →
    target path, for an obstacle to be put on."""
    along = rng.uniform(0.3, 1.0)
    points = robot.joint_points(start + along * (target - start))
    link = int(rng.integers(3, 7))  # the forearm, wrist and hand links
    point = points[link] + rng.uniform() * (points[link + 1] - points[link])
    return Placement(point, robot.joint_points(start)[link], DELTA, round(zeta, 4))


Job = tuple[int, str, str]
"""A campaign run: (seed, terminal set, body model)."""


def jobs(seeds: Sequence[int], terminals: Sequence[str], models: Sequence[str] = ("segments",)) -> list[Job]:
    """Every run of a campaign, in its order: seed after seed, each body model, each terminal set."""
    return [(seed, terminal, model) for seed in seeds for model in models for terminal in terminals]


def sweep_cases(seeds: Sequence[int], terminals: Sequence[str], models: Sequence[str] = ("segments",)) -> list:
    """The campaign as a sweep: one :class:`ergsim.sweep.cases.Case` per run, each scene's
    scenario validated (the scene's parameters are the row's parameter columns)."""

    cases = []
    scenes: dict[int, Case] = {}
    for index, (seed, terminal, model) in enumerate(jobs(seeds, terminals, models)):
        scene = scenes.setdefault(seed, generate(seed))
        name = f"campaign_{seed}_{terminal}_{model}"
        document = scene.scenario(TERMINAL_SETS[terminal], name, model)
        source = f"<campaign case {seed}, {terminal}, {model}>"
        resolved = scenario_from_document(document, source).resolved
        params = {
            "seed": seed,
            "terminal": terminal,
            "model": model,
            "erg_rate": scene.erg_rate,
            "zeta": scene.zeta,
            "obstacles": len(scene.entries),
            "target_admissible": scene.target_admissible,
        }
        names = [entry["name"] for _, entry in scene.entries]
        cases.append(SweepCase(index, name, params, resolved, source, meta={"obstacles": names}))
    return cases


def derive(case, row: dict) -> dict:
    """The campaign's columns of a run's row: over the scene's obstacles, the largest violation
    and least clearance of the ERG's model, the least mesh clearance and the deepest mesh
    violation (m), and the limits exceeded (comma-separated reflex kinds)."""
    names = case.meta["obstacles"]
    mesh = [row.get(f"min_mesh_clearance.{name}") for name in names]
    mesh = [m for m in mesh if m is not None]
    return {
        "max_violation": max(row[f"max_violation.{name}"] for name in names),
        "min_clearance": min(row[f"min_clearance.{name}"] for name in names),
        "min_mesh_clearance": min(mesh, default=None),
        "max_mesh_violation": max((max(-m, 0.0) for m in mesh), default=None),
        "limit_violations": ",".join(kind for kind in REFLEX_KINDS if row[f"max_violation.{kind}"] > 0),
    }


def run_case(seed: int, terminal: str, model: str = "segments") -> dict:
    """Run the case of ``seed`` with the terminal set named ``terminal`` (``paper`` or
    ``default``) and the body model ``model`` (``segments`` or ``capsules``) here, measuring the
    mesh clearances too; return its row (as a campaign writes it)."""
    (case,) = sweep_cases([seed], [terminal], [model])
    result = run_sweep_case(case, RunOptions(logs="none"))
    if result.row.get("status") != "failed":
        result.row.update(derive(case, result.row))
    return make_row(case, result)


def paired_time_cost(
    results: Sequence[dict],
    slower: str = "default",
    faster: str = "paper",
    model: str = "segments",
    group: tuple[str, str] | None = None,
    metric: str = "time_to_reach_s",
) -> dict:
    """What terminal set ``slower`` costs in speed against ``faster`` on the same scenes, with
    the body model ``model`` (or, for another campaign's rows, those whose column ``group[0]``
    is ``group[1]``: the limits campaign's plant).

    Medians over reached runs alone compare different scenes; this pairs them: scenes both
    reached, the median of their time difference (s) and of its ratio, and the scenes reached
    by only one of the two. ``metric``: the time compared (``time_to_reach_s``, to q_r; the
    static campaign's scenes, whose targets obstacles often hide, compare ``time_to_settle_s``).
    """
    column, value = group if group is not None else ("model", model)

    def finished(row: dict) -> bool:
        return row.get("status") not in (None, "failed")

    by_job = {(r["seed"], r["terminal"]): r for r in results if finished(r) and r.get(column) == value}
    seeds = sorted({seed for seed, terminal in by_job if (seed, slower) in by_job and (seed, faster) in by_job})
    extra, ratio, only_slower, only_faster = [], [], 0, 0
    for seed in seeds:
        t_slow, t_fast = by_job[seed, slower].get(metric), by_job[seed, faster].get(metric)
        if t_slow is not None and t_fast is not None:
            extra.append(t_slow - t_fast)
            if t_fast > 0:
                ratio.append(t_slow / t_fast)
        elif t_slow is not None:
            only_slower += 1
        elif t_fast is not None:
            only_faster += 1
    return {
        "metric": metric,
        "scenes": len(seeds),
        "both_reached": len(extra),
        "median_extra_time_s": float(np.median(extra)) if extra else math.nan,
        "p90_extra_time_s": float(np.percentile(extra, 90)) if extra else math.nan,
        "median_time_ratio": float(np.median(ratio)) if ratio else math.nan,
        f"only_{slower}_reached": only_slower,
        f"only_{faster}_reached": only_faster,
    }


def failures(results: Sequence[dict]) -> list[str]:
    """Why a campaign fails (exit 1), for the runs with the default terminal set (the paper's
    set is compared, not judged): one message per run that violated an obstacle by more than
    VIOLATION_TOLERANCE in its own model (segments or capsules), per capsule run whose meshes
    crossed an obstacle by more (the capsules cover the meshes), and per run that did not
    complete."""
    messages = []
    for result in results:
        if result["terminal"] != "default":
            continue
        model = result["model"]
        where = f"seed {result['seed']} ({model}, default set)"
        violation = result.get("max_violation") or 0.0
        if violation > VIOLATION_TOLERANCE:
            messages.append(f"VIOLATION: {where}: {1e3 * violation:.2f} mm into an obstacle")
        mesh = result.get("max_mesh_violation") or 0.0
        if model == "capsules" and mesh > VIOLATION_TOLERANCE:
            messages.append(f"MESH VIOLATION: {where}: the link meshes {1e3 * mesh:.2f} mm into an obstacle")
        if result.get("status") != "completed":
            why = result.get("error") or "no error recorded"
            messages.append(f"FAILED: {where}: {result.get('status')}: {why}")
    return messages


def table(results: Sequence[dict]) -> list[dict]:
    """Per body model and terminal set: scenes, violations beyond VIOLATION_TOLERANCE of the
    ERG's model and of the meshes, time to reach, Δ = 0."""
    rows = []
    groups = dict.fromkeys((r["model"], r["terminal"]) for r in results)
    for model, terminal in groups:
        every = [r for r in results if r["model"] == model and r["terminal"] == terminal]
        runs = [r for r in every if r.get("max_violation") is not None]
        reached = [r["time_to_reach_s"] for r in runs if r.get("time_to_reach_s") is not None]
        settled = [r["time_to_settle_s"] for r in runs if r.get("time_to_settle_s") is not None]
        meshes = [r["max_mesh_violation"] for r in runs if r.get("max_mesh_violation") is not None]
        rows.append(
            {
                "model": model,
                "terminal": terminal,
                "sets": "+".join(TERMINAL_SETS[terminal]),
                "runs": len(runs),
                "failed": sum(r.get("status") != "completed" for r in every),
                "violations": sum(r["max_violation"] > VIOLATION_TOLERANCE for r in runs),
                "worst_violation_mm": 1e3 * max((r["max_violation"] for r in runs), default=0.0),
                "mesh_violations": sum(m > VIOLATION_TOLERANCE for m in meshes),
                "worst_mesh_violation_mm": 1e3 * max(meshes, default=0.0),
                "reached": len(reached),
                "median_time_to_reach_s": float(np.median(reached)) if reached else math.nan,
                "settled": len(settled),
                "median_time_to_settle_s": float(np.median(settled)) if settled else math.nan,
                "median_dsm_zero_fraction": float(np.median([r["dsm_zero_fraction"] for r in runs]))
                if runs
                else math.nan,
                "limit_violations": sum(bool(r["limit_violations"]) for r in runs),
            }
        )
    return rows


def manifest(scenes: int, seed: int) -> dict:
    """The campaign's ``sweep.json``: its scenes, axes and metrics (``ergsim plot`` reads them)."""
    return {
        "name": "campaign",
        "description": f"campaign: {scenes} random static scenes from seed {seed}",
        "scenes": scenes,
        "first_seed": seed,
        "ergsim": ergsim.__version__,
        "axes": ["zeta", "terminal", "model", "erg_rate", "seed"],
        "metrics": ["max_violation", "min_clearance", "max_mesh_violation", "time_to_reach_s", "time_to_settle_s"],
    }


def paired_sentence(what: str, pair: dict) -> str:
    """One paragraph of :func:`paired_time_cost`'s figures (``what``: the scenes' group)."""
    done = "settled" if pair.get("metric") == "time_to_settle_s" else "reached"
    return (
        f"Same scenes ({what}), ergsim's default set against [energy]: of {pair['scenes']} scenes both {done} "
        f"{pair['both_reached']}, taking a median {pair['median_extra_time_s']:+.2f} s longer "
        f"(90th percentile {pair['p90_extra_time_s']:+.2f} s; median ratio {pair['median_time_ratio']:.2f}); "
        f"{pair['only_default_reached']} {done} only with the default set, "
        f"{pair['only_paper_reached']} only with the paper's."
    )


def markdown(rows: list[dict], scenes: int, seed: int, paired: dict[str, dict] | None = None) -> str:
    """The campaign's ``table.md``: :func:`table`'s rows, then the paired time cost per body model."""
    columns = (
        "body model", "terminal set", "runs", "violations > 0.5 mm (model)", "worst (mm)",
        "mesh violations > 0.5 mm", "worst mesh (mm)", "reached q_r", "median time to reach (s)",
        "settled", "median time to settle (s)", "median Δ = 0 share", "runs with limit violations", "failed",
    )  # fmt: skip
    cells = [
        (
            row["model"],
            row["sets"],
            row["runs"],
            row["violations"],
            f"{row['worst_violation_mm']:.2f}",
            row["mesh_violations"],
            f"{row['worst_mesh_violation_mm']:.2f}",
            row["reached"],
            f"{row['median_time_to_reach_s']:.2f}",
            row["settled"],
            f"{row['median_time_to_settle_s']:.2f}",
            f"{row['median_dsm_zero_fraction']:.3f}",
            row["limit_violations"],
            row["failed"],
        )
        for row in rows
    ]
    lines = [f"Campaign: {scenes} scenes from seed {seed}.", "", *markdown_lines(columns, cells)]
    for model, pair in (paired or {}).items():
        if pair["scenes"]:
            lines += ["", paired_sentence(model, pair)]
    return "\n".join(lines)


def written_by_campaign(path: Path) -> bool:
    """Whether ``path`` is a scenario file a campaign wrote (:data:`CASE_HEADER`); never blocks."""
    try:
        head = files.read_bytes(path, "scenario", head=64).decode("utf-8", "replace")
    except files.FileRefused:
        return False
    return head.startswith(CASE_HEADER)


def write_case_files(documents: dict[Path, dict]) -> None:
    """Write each scenario document to its file (YAML headed by :data:`CASE_HEADER`); refused
    (:class:`ergsim.outputs.OutputError`, nothing written) if one of the files exists and was not
    written by a campaign."""
    for path in documents:
        if path.exists() and not written_by_campaign(path):
            raise OutputError(f"{path}: exists and was not written by ergsim campaign; choose another -o")
    for path, document in documents.items():
        path.write_text(f"{CASE_HEADER}\n" + yaml.safe_dump(document, sort_keys=False))


def case_documents(case_seed: int, terminals: Sequence[str], models: Sequence[str], output: Path) -> dict[Path, dict]:
    """The scenario documents of one case (``ergsim campaign --case``), by the file each goes to
    in ``output``: one per body model and terminal set, to be run with logs and plotted."""
    case = generate(case_seed)
    documents = {}
    for terminal, model in ((t, m) for m in models for t in terminals):
        name = f"case_{case_seed}_{terminal}" if len(models) == 1 else f"case_{case_seed}_{terminal}_{model}"
        documents[output / f"{name}.yaml"] = case.scenario(TERMINAL_SETS[terminal], name, model)
    return documents
