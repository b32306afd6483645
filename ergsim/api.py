"""ergsim's Python API: load a scenario, run it, read its log.

The same steps as ``ergsim validate``, ``ergsim run`` and ``ergsim plot`` take, from Python::

    import ergsim

    scenario = ergsim.load("scenarios/exp3_wall_with_dsm.yaml", set={"obstacles.walls[0].zeta": 0.05})
    result = ergsim.run(scenario, output="outputs")
    print(result.status, result.summary["min_clearance"]["wall"], result.log)
    t, delta = ergsim.read_log(result.log).series("/erg/state", "delta")

Errors are the command line's: a scenario that does not validate raises
:class:`ergsim.scenario.ScenarioError` (its message names the file, line and key path), a log
that cannot be read :class:`ergsim.log.LogError`. Units are SI, angles in radians.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import yaml

from ergsim.log import RunLogContents
from ergsim.log import read_log as _read_log
from ergsim.logged_run import RunResult, run_scenario
from ergsim.scenario import Scenario, load_scenario
from ergsim.simulation import BareSummary
from ergsim.simulation import simulate as _simulate
from ergsim.summary import Summary

__all__ = ["BareSummary", "RunLogContents", "RunResult", "Scenario", "Summary", "load", "read_log", "run", "simulate"]


#: What PyYAML appends to a document that is a bare scalar.
YAML_DOCUMENT_END = "...\n"


def _override(key: str, value: object) -> str:
    """``key=value`` as ``--set`` takes it: the value written as YAML in flow style (lists in
    brackets, strings bare), so it is read back as the same value."""
    if not isinstance(key, str) or not key:
        raise TypeError(f"a key path of set= must be a non-empty string, got {key!r}")
    text = yaml.safe_dump(value, default_flow_style=True, width=float("inf"), allow_unicode=True)
    return f"{key}={text.removesuffix(YAML_DOCUMENT_END).strip()}"


def load(path: str | Path, set: Mapping[str, object] | Sequence[str] | None = None) -> Scenario:
    """Read, merge and validate the scenario file at ``path``, as ``ergsim validate`` does.

    Args:
        path: a scenario YAML file.
        set: key paths and their values, applied after the file's includes, as ``--set`` applies
            them: a mapping (``{"duration": 2.0, "erg.terminal": ["energy", "clearance"],
            "obstacles.walls[0].zeta": 0.05}``, values in the YAML file's units) or
            ``"key=value"`` strings with YAML values (``["duration=2", "erg.kernel=python"]``).

    Returns:
        The validated, immutable scenario (its warnings in ``Scenario.warnings``).

    Raises:
        ScenarioError: every problem at once, each with its file, line and key path.
    """
    if set is None:
        overrides: list[str] = []
    elif isinstance(set, Mapping):
        overrides = [_override(key, value) for key, value in set.items()]
    elif isinstance(set, str):
        raise TypeError('set= takes a mapping or a list of "key=value" strings, not one string')
    else:
        overrides = list(set)
    return load_scenario(path, overrides)


def run(
    scenario: Scenario | str | Path,
    output: str | Path = "outputs",
    *,
    force: bool = False,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Simulate ``scenario`` and write its MCAP log and summary.json, as ``ergsim run`` does.

    Args:
        scenario: a :func:`load`-ed scenario, or a scenario file's path (loaded as it is).
        output: the output root; the run writes into ``output/<scenario name>/``.
        force: replace the files of an earlier run in a folder that is not ergsim's own
            (ergsim's own run folders are replaced without it).
        progress: called with the simulated time (s) as the run advances.

    Returns:
        The run's :class:`~ergsim.logged_run.RunResult`: ``status`` (``completed``, ``failed``,
        ``interrupted``, ...), ``summary`` (summary.json's content), ``log`` (the MCAP file's
        path), ``summary_path`` and ``passed`` (completed and every ``expect:`` check passed).
        A run that fails or is interrupted still returns with its log finalised.

    Raises:
        ScenarioError: a path was given and the file does not validate.
        OutputError: the output folder holds files ergsim did not write and ``force`` is false.
    """
    if not isinstance(scenario, Scenario):
        scenario = load(scenario)
    return run_scenario(scenario, Path(output), progress=progress, force=force)


def read_log(path: str | Path) -> RunLogContents:
    """Read a run's MCAP log (this version's or an earlier one's; a log cut short too).

    ``read_log(path).series(topic, field)`` gives a channel's times (s) and values as arrays,
    e.g. ``series("/erg/state", "delta")`` or ``series("/robot/joint_state", "position")``;
    ``.metadata`` holds the scenario and the versions that made it.

    Raises:
        LogError: the file cannot be read or is not a log.
    """
    return _read_log(path)


def simulate(scenario: Scenario, mesh: bool = False) -> Summary | BareSummary:
    """Run ``scenario`` in memory (no log, no files) and return its summary: a
    :class:`~ergsim.summary.Summary` (``status``, ``min_clearance``, ``max_violation``,
    ``reflexes``...: summary.json's figures as attributes), or a :class:`BareSummary` (status
    and error) for a run that failed before its metrics existed. ``mesh``: also PyBullet's mesh
    clearances (``min_mesh_clearance``), as ``ergsim run`` measures them."""
    return _simulate(scenario, mesh=mesh)
