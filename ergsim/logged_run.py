"""Running one scenario into its output folder: the MCAP log and summary.json.

The run writes into ``<output root>/<scenario name>/``:

- ``<name>.mcap``: the log (written as ``<name>.mcap.partial`` and renamed when finalised, so
  a run killed outright leaves nothing that looks complete);
- ``summary.json``: the run's metrics (:mod:`ergsim.summary`) and the expectation checks;
- the marker of :mod:`ergsim.outputs`, saying the folder is ergsim's, so a re-run may replace
  its files.

An interrupted (Ctrl-C) or failed run still finalises its log and writes its summary, with
``status`` ``interrupted`` or ``failed``.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import ergsim
from ergsim.build import World, build_world, plant_for, plant_record
from ergsim.erg.native import kernel_metadata
from ergsim.log import RunLog, jsonable
from ergsim.log.live import LiveView
from ergsim.outputs import check_output, prepare_output, write_json
from ergsim.scenario import Scenario
from ergsim.sim.status import COMPLETED, FAILED, INTERRUPTED
from ergsim.simulation import BareSummary, StopRequest, run_episode


@dataclass
class RunResult:
    """Where a run wrote and what it found. ``stop_requested``: Ctrl-C was pressed during the
    run (its status is ``interrupted`` unless the loop had already ended)."""

    scenario: str
    directory: Path
    log: Path
    summary_path: Path
    summary: dict
    stop_requested: bool = False

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def passed(self) -> bool:
        return self.status == COMPLETED and all(row["passed"] for row in self.summary["expectations"])


def versions() -> dict[str, str]:
    """ergsim, pinocchio, pybullet and numpy versions (for the log's metadata)."""
    found = {"ergsim": ergsim.__version__}
    for package, key in (("pin", "pinocchio"), ("pybullet", "pybullet"), ("numpy", "numpy")):
        try:
            found[key] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[key] = "unknown"
    return found


def run_scenario(
    scenario: Scenario,
    output_root: Path,
    progress: Callable[[float], None] | None = None,
    force: bool = False,
    world: World | None = None,
    time_limit_s: float | None = None,
    live: LiveView | None = None,
    instrument=None,
    pass_on_late_stop: bool = True,
) -> RunResult:
    """Simulate ``scenario`` and write its log and summary under ``output_root/<name>/``.

    ``world`` is the scenario's :func:`~ergsim.build.build_world` if already built (a world
    can run any number of times); by default it is built here. ``time_limit_s``: a run past
    this wall time ends as ``timed_out`` (:func:`~ergsim.simulation.run_episode`). ``live``: serve
    the run's channels on Foxglove's WebSocket server while it runs, paced (:mod:`ergsim.log.live`);
    the server stops after the log is finalised. ``instrument``: see
    :func:`~ergsim.simulation.run_episode` (``ergsim bench``'s whole-run mode times the parts with it).

    Raises :class:`~ergsim.outputs.OutputError` if the folder holds foreign files, and the
    world's errors (bad input), before anything is written. Once the log is open, whatever
    happens ends the run: Ctrl-C with status ``interrupted`` (the first one at the end of the
    current control tick), an exception with ``failed``; either way the log and summary are
    finalised and the result returned. A Ctrl-C after the last tick (while the summary is made)
    is passed on once the run is written (:class:`~ergsim.simulation.StopRequest`), unless
    ``pass_on_late_stop`` is False: the caller then reads :attr:`RunResult.stop_requested`.
    """
    directory = Path(output_root) / scenario.name
    check_output(directory, force)
    log_path = directory / f"{scenario.name}.mcap"
    summary_path = directory / "summary.json"
    if world is None:
        world = build_world(scenario)
    episode = world.start()
    serving = live.serving(scenario.name) if live is not None else nullcontext()
    stop_request = StopRequest(pass_on=pass_on_late_stop)
    with plant_for(episode, mesh=True) as (plant, mesh), stop_request as stop, serving as server:
        prepare_output(directory, scenario.name, force)
        log = RunLog(
            log_path,
            scenario.name,
            scenario.resolved_yaml(),
            scenario.source if scenario.source is not None and scenario.source.is_file() else None,
            {
                **versions(),
                **kernel_metadata(
                    scenario.erg.kernel, episode.governor.kernel_name if episode.governor is not None else "none"
                ),
            },
            constraint_names=episode.governor.term_names if episode.governor is not None else (),
            obstacle_names=[o.name for o in episode.true_obstacles],
            perceived_names=list(episode.perceived),
            plant=plant_record(world),
            robot_description=world.robot.description.urdf,
            live=server.context if server is not None else None,
        )
        pacer = (server.pacer(log, plant.dt),) if server is not None else ()
        try:
            with log:  # anything raised in here closes the log as failed (interrupted) first
                summary = run_episode(
                    episode,
                    plant,
                    mesh,
                    log=log,
                    progress=progress,
                    stop=stop,
                    observers=pacer,
                    time_limit_s=time_limit_s,
                    instrument=instrument,
                )
                summary.log = log_path.name
                data = jsonable(summary.to_json())
                log.close(summary.status, data)
                write_json(summary_path, data)
        except (Exception, KeyboardInterrupt) as exc:
            status = INTERRUPTED if isinstance(exc, KeyboardInterrupt) else FAILED
            bare = BareSummary(scenario.name, status, plant.t, f"{type(exc).__name__}: {exc}", [], [], log_path.name)
            data = jsonable(bare.to_json())
            write_json(summary_path, data)
    return RunResult(scenario.name, directory, log_path, summary_path, data, stop.requested)
