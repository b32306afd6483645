"""``python -m ergsim.cli.layout [SCENARIO] [OUT]``: write the Foxglove layout of a scenario's runs
(default Exp. 6 into docs/foxglove-layout.json, the layout docs/log.md describes)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import foxglove.layouts as fl

from ergsim.build import build_world
from ergsim.log import layout
from ergsim.log.layout import DOCS_LAYOUT, DOCS_SCENARIO, text
from ergsim.scenario import load_scenario


def layout_for_scenario(path: Path | str) -> fl.Layout:
    """The Foxglove layout (:mod:`ergsim.log.layout`) for a run of the scenario file: its DSM
    terms, obstacles and speed limits, from its world. (Here, not in ergsim.build: foxglove's
    layouts cost ~80 ms to import, which a run does not need.)"""
    world = build_world(load_scenario(path))
    episode = world.start()
    terms = episode.governor.term_names if episode.governor is not None else ()
    return layout.build(terms, [o.name for o in episode.true_obstacles], world.limits.dq_max.tolist())


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    scenario = args[0] if args else DOCS_SCENARIO
    out = Path(args[1] if len(args) > 1 else DOCS_LAYOUT)
    out.write_text(text(layout_for_scenario(scenario)), encoding="utf-8")
    print(f"{out}: the Foxglove layout of {scenario}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
