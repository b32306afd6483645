"""A Foxglove layout for a run's log, built with foxglove-sdk's typed layouts (``foxglove.layouts``).

The layout (Foxglove: *Layouts* → *Import from file*) shows:

- the 3-D scene: ``/scene`` (obstacles, people, distance lines), ``/scene/robot`` (the Panda's
  meshes) and ``/scene/body`` (the ERG's capsules) as three layers, on the ``/tf`` frames;
- Δ and each DSM term κ·margin (``/erg/state``);
- each obstacle's clearance (the ERG's body model) with its δ (``/constraints/clearance``);
- the joint speeds, labelled with their limits, and the least margin to them;
- the events (``/events``, Foxglove's Log panel; the kind is the name column).

A map entry is addressed as Foxglove reads a protobuf map, a list of {key, value}:
``/erg/state.delta_terms[:]{key=="torque"}.value``. The names come from a log (its channels'
metadata: :func:`layout_for`) or from a scenario's world (:func:`build`, through
:func:`ergsim.cli.layout.layout_for_scenario`); ``docs/foxglove-layout.json`` is Exp. 6's, written by
``python -m ergsim.cli.layout``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import foxglove.layouts as fl

from ergsim.log.scene import WORLD_FRAME
from ergsim.log.schemas import (
    BODY_SCENE_TOPIC,
    CLEARANCE_TOPIC,
    ERG_STATE_TOPIC,
    EVENTS_TOPIC,
    JOINT_STATE_TOPIC,
    ROBOT_SCENE_TOPIC,
    SCENE_TOPIC,
)

#: The scenario whose layout ships in docs/ (the heaviest of the paper's experiments).
DOCS_SCENARIO = "scenarios/exp6_human_follow_reference.yaml"
DOCS_LAYOUT = "docs/foxglove-layout.json"


def entry(topic: str, field: str, key: str, value: str = "") -> str:
    """The FoxQL path of a map entry: ``topic.field[:]{key=="key"}.value[.value]``."""
    quoted = json.dumps(key)
    return f"{topic}.{field}[:]{{key=={quoted}}}.value" + (f".{value}" if value else "")


def build(
    terms: Sequence[str],
    obstacles: Sequence[str],
    speed_limits: Sequence[float],
) -> fl.Layout:
    """The layout for a run with DSM ``terms``, ``obstacles`` and joint ``speed_limits`` (rad/s)."""
    scene = fl.ThreeDeePanel(
        title="the 3-D scene: meshes, the ERG's body, obstacles",
        config=fl.ThreeDeeConfig(
            follow_tf=WORLD_FRAME,
            topics={
                topic: fl.BaseRendererSceneUpdateTopicSettings(visible=True)
                for topic in (SCENE_TOPIC, ROBOT_SCENE_TOPIC, BODY_SCENE_TOPIC)
            },
            camera_state=fl.ThreeDeeCameraState(distance=3.0, phi=60.0, theta_offset=45.0, target=(0.3, 0.0, 0.4)),
        ),
    )
    dsm = fl.PlotPanel(
        title="Δ and the DSM terms κ·margin (–)",
        config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=f"{ERG_STATE_TOPIC}.delta", label="Δ", line_size=2.0)]
            + [fl.PlotSeries(value=entry(ERG_STATE_TOPIC, "delta_terms", name), label=name) for name in terms],
            show_legend=True,
            y_axis_label="κ·margin (–)",
        ),
    )
    clearances = fl.PlotPanel(
        title="clearances (m) and their δ",
        config=fl.PlotConfig(
            paths=[
                series
                for name in obstacles
                for series in (
                    fl.PlotSeries(value=entry(CLEARANCE_TOPIC, "obstacles", name, "clearance"), label=name),
                    fl.PlotSeries(
                        value=entry(CLEARANCE_TOPIC, "obstacles", name, "delta"),
                        label=f"{name}: δ",
                        line_style="dashed",
                    ),
                )
            ],
            show_legend=True,
            y_axis_label="m",
        ),
    )
    speeds = fl.PlotPanel(
        title="joint speeds (rad/s) against their limits",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(value=f"{JOINT_STATE_TOPIC}.dq[{i}]", label=f"q̇{i + 1} (|q̇| ≤ {limit:g})")
                for i, limit in enumerate(speed_limits)
            ]
            + [
                fl.PlotSeries(
                    value=entry(CLEARANCE_TOPIC, "limits", "joint_velocity"),
                    label="least margin to the speed limits",
                    line_style="dashed",
                )
            ],
            show_legend=True,
            y_axis_label="rad/s",
        ),
    )
    events = fl.LogPanel(title="events", config=fl.LogConfig(topic_to_render=EVENTS_TOPIC, show_name=True))
    plots = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(content=panel) for panel in (dsm, clearances, speeds)],
    )
    right = fl.SplitContainer(
        direction="column", items=[fl.SplitItem(proportion=3, content=plots), fl.SplitItem(content=events)]
    )
    halves = [fl.SplitItem(proportion=1, content=scene), fl.SplitItem(proportion=1, content=right)]
    return fl.Layout(content=fl.SplitContainer(direction="row", items=halves))


def layout_for(contents, speed_limits: Sequence[float]) -> fl.Layout:
    """The layout for a log (:func:`ergsim.log.read_log`), from the names its channels declare."""
    return build(
        contents.declared_names(ERG_STATE_TOPIC, "delta_terms"),
        contents.declared_names(CLEARANCE_TOPIC, "obstacles"),
        speed_limits,
    )


def text(layout: fl.Layout) -> str:
    """The layout file's text: its JSON, indented, ending with a newline."""
    return json.dumps(json.loads(layout.to_json()), indent=2, ensure_ascii=False) + "\n"


def topics_named(document: dict) -> set[str]:
    """Every topic a layout names: the 3-D panel's topics, the Log panel's, each plot path's."""
    found: set[str] = set()

    def visit(node) -> None:
        if isinstance(node, dict):
            config = node.get("config", {}) if node.get("type") == "panel" else {}
            found.update(config.get("topics", {}))
            if "topicToRender" in config:
                found.add(config["topicToRender"])
            for series in config.get("paths", []):
                found.add(topic_of(series["value"]))
            for value in node.values():
                visit(value)
        elif isinstance(node, list):
            for value in node:
                visit(value)

    visit(document)
    return found


def topic_of(path: str) -> str:
    """The topic of a FoxQL path: what comes before its first field (``/erg/state.delta`` →
    ``/erg/state``)."""
    return path.split(".", 1)[0]
