"""The Foxglove layout in docs/: generated from Exp. 6 (not kept by hand), and every topic, map
key and field it plots exists in a real log of Exp. 6."""

from __future__ import annotations

import json
import re

import numpy as np

from ergsim.cli.layout import layout_for_scenario
from ergsim.log import read_log
from ergsim.log.layout import DOCS_LAYOUT, DOCS_SCENARIO, layout_for, text, topics_named
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario
from tests.paths import ROOT

ENTRY = re.compile(r'^(?P<topic>/[^.]+)\.(?P<field>\w+)\[:\]\{key==(?P<key>"[^"]*")\}\.value(?:\.(?P<inner>\w+))?$')
PLAIN = re.compile(r"^(?P<topic>/[^.]+)\.(?P<field>\w+)(?:\[(?P<index>\d+)\])?$")


def test_the_shipped_layout_is_exp6_s_generated_one() -> None:
    shipped = (ROOT / DOCS_LAYOUT).read_text(encoding="utf-8")
    assert shipped == text(layout_for_scenario(ROOT / DOCS_SCENARIO)), "run: python -m ergsim.cli.layout"


def test_every_topic_and_series_of_the_layout_is_in_a_log(tmp_path) -> None:
    document = json.loads((ROOT / DOCS_LAYOUT).read_text(encoding="utf-8"))
    scenario = load_scenario(ROOT / DOCS_SCENARIO, ["duration=0.3"])
    contents = read_log(run_scenario(scenario, tmp_path).log)
    named = topics_named(document)
    assert named >= {"/scene", "/scene/robot", "/scene/body", "/events", "/erg/state", "/constraints/clearance"}
    for topic in named:  # a channel of the log; all but /events (no event in 0.3 s) hold messages
        assert topic in contents.messages and topic in contents.schema_names, f"the log has no {topic}"
        assert contents.messages[topic] or topic == "/events", topic
    paths = []

    def collect(node) -> None:
        if isinstance(node, dict):
            paths.extend(series["value"] for series in node.get("config", {}).get("paths", []))
            for value in node.values():
                collect(value)
        elif isinstance(node, list):
            for value in node:
                collect(value)

    collect(document)
    assert len(paths) > 20
    for path in paths:  # every series is a numeric series of the log
        found = ENTRY.match(path) or PLAIN.match(path)
        assert found, path
        parts = found.groupdict()
        if "key" in parts:
            key = json.loads(parts["key"])
            assert key in contents.declared_names(parts["topic"], parts["field"]), path
            field = ".".join(p for p in (parts["field"], key, parts["inner"]) if p)
            _, values = contents.series(parts["topic"], field)
        else:
            _, values = contents.series(parts["topic"], parts["field"])
            if parts["index"] is not None:
                values = values[:, int(parts["index"])]
        assert values.ndim == 1 and np.isfinite(values).any(), path
    # The layout of the log itself (its declared names) is the scenario's.
    from ergsim.build import build_world

    speed_limits = build_world(scenario).limits.dq_max.tolist()
    assert text(layout_for(contents, speed_limits)) == text(layout_for_scenario(ROOT / DOCS_SCENARIO))
