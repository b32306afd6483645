"""Each figure of ergsim.plot drawn from real runs: the plotted data is the log's data, every axis
says its unit, events and Δ = 0 stretches are marked, overlays and truncated logs work."""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import to_hex
from matplotlib.container import BarContainer
from matplotlib.figure import Figure

from ergsim.build import build_world
from ergsim.log import LogError, RunLog, read_log
from ergsim.logged_run import run_scenario
from ergsim.plot import FIGURES, NothingToPlot, plot_logs, prepare
from ergsim.plot.figures import clearances, compute_time, dsm, end_effector, joint_references, reference_errors
from ergsim.robot import PandaDescription, Payload, RobotModel
from ergsim.scenario import load_scenario
from tests.runs import short_scenario

UNIT = re.compile(r"\(.+\)")
TIME_FIGURES = ("joint_references", "reference_errors", "dsm", "end_effector", "clearances", "safety_comparison")


def lines(ax: Axes, gid: str, label: str | None = None) -> list:
    return [line for line in ax.get_lines() if line.get_gid() == gid and (label is None or line.get_label() == label)]


def one_line(ax: Axes, gid: str, label: str | None = None):
    found = lines(ax, gid, label)
    assert len(found) == 1, f"expected one {gid!r} line labelled {label!r} on {ax.get_ylabel()!r}, got {len(found)}"
    return found[0]


def data_axes(figure: Figure) -> list[Axes]:
    return [ax for ax in figure.axes if ax.get_visible()]


def event_xs(ax: Axes, gid: str) -> np.ndarray:
    xs = [
        segment[0][0]
        for c in ax.collections
        if isinstance(c, LineCollection) and c.get_gid() == gid
        for segment in c.get_segments()
    ]
    return np.sort(np.array(xs))


def span_extent(patch) -> tuple[float, float]:
    if hasattr(patch, "get_x"):
        return patch.get_x(), patch.get_x() + patch.get_width()
    xy = np.asarray(patch.get_xy())
    return float(xy[:, 0].min()), float(xy[:, 0].max())


def q_nearest(contents, times: np.ndarray) -> np.ndarray:
    t, q = contents.series("/robot/joint_state", "q")
    index = np.array([int(np.argmin(np.abs(t - s))) for s in times])
    return q[index]


def test_figure_names_in_order():
    assert list(FIGURES) == [
        "joint_references",
        "reference_errors",
        "dsm",
        "end_effector",
        "clearances",
        "compute_time",
        "safety_comparison",
    ]


def test_figures_are_agg_and_headless():
    """Importing ergsim.plot and drawing never touches pyplot (no global figure state, no GUI)."""
    code = (
        "import sys, ergsim.plot, ergsim.plot.figures as f; "
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_joint_references_plot_the_logged_series(runs):
    contents = runs.wall.contents
    figure = joint_references([contents])
    assert isinstance(figure.canvas, FigureCanvasAgg)
    axes = data_axes(figure)
    assert len(axes) == 7
    t, q_v = contents.series("/erg/state", "q_v")
    _, q_r = contents.series("/erg/state", "q_r")
    ax = axes[2]  # joint 3
    line = one_line(ax, "q_v")
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_array_equal(line.get_ydata(), q_v[:, 2])
    np.testing.assert_array_equal(one_line(ax, "q_r").get_ydata(), q_r[:, 2])
    q_line = one_line(ax, "q")
    times = np.asarray(q_line.get_xdata())
    assert 0.009 < np.median(np.diff(times)) < 0.011  # the 1 kHz log plotted at 100 Hz
    t_all, q_all = contents.series("/robot/joint_state", "q")
    index = np.searchsorted(t_all, times)
    np.testing.assert_array_equal(t_all[index], times)
    np.testing.assert_array_equal(q_line.get_ydata(), q_all[index, 2])
    assert "$q_3$ (rad)" in ax.get_ylabel()
    # the line style tells the series apart
    assert one_line(ax, "q").get_linestyle() == "-"
    assert one_line(ax, "q_r").get_linestyle() != one_line(ax, "q_v").get_linestyle() != "-"


def test_reference_errors_are_the_norms(runs):
    contents = runs.wall.contents
    top, bottom = data_axes(reference_errors([contents]))
    t, q_r = contents.series("/erg/state", "q_r")
    _, q_v = contents.series("/erg/state", "q_v")
    line = one_line(top, "qr_qv")
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_allclose(line.get_ydata(), np.linalg.norm(q_r - q_v, axis=1))
    expected = np.linalg.norm(q_r - q_nearest(contents, t), axis=1)
    np.testing.assert_allclose(one_line(bottom, "qr_q").get_ydata(), expected)
    assert "‖$q_r − q_v$‖ (rad)" in top.get_ylabel() and "(rad)" in bottom.get_ylabel()


def test_dsm_lines_shading_and_scale(runs):
    contents = runs.wall.contents
    figure = dsm([contents])
    delta_ax, *term_axes = data_axes(figure)
    t, delta = contents.series("/erg/state", "delta")
    line = one_line(delta_ax, "delta")
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_array_equal(line.get_ydata(), delta)
    assert delta_ax.get_ylabel() == "Δ (–)"
    names = list(contents.messages["/erg/state"][0]["delta_terms"])
    assert len(term_axes) == len(names)
    lowest = np.inf
    for name, ax in zip(names, term_axes, strict=True):
        _, values = contents.series("/erg/state", f"delta_terms.{name}")
        np.testing.assert_array_equal(one_line(ax, f"term:{name}").get_ydata(), values)
        assert ax.get_ylabel() == "κ·margin (–)"
        lowest = min(lowest, np.nanmin(values))
    # Δ hits 0 in this run (a term goes below zero); those terms stay visible, nothing is clipped at 0
    assert (delta <= 0).any() and lowest < 0
    assert delta_ax.get_yscale() == "symlog"
    for ax in [delta_ax, *term_axes]:
        assert ax.get_ylim()[0] < lowest
    # the Δ = 0 stretches are shaded on every axis and cover exactly the ticks with Δ = 0
    zero_ticks = t[delta <= 0]
    for ax in [delta_ax, *term_axes]:
        spans = [span_extent(p) for p in ax.patches if p.get_gid() == "delta_zero"]
        assert spans, f"no Δ = 0 shading on {ax.get_title(loc='left')!r}"
        covered = np.zeros(t.size, dtype=bool)
        for start, end in spans:
            covered |= (t >= start - 1e-9) & (t < end - 1e-9)
        np.testing.assert_array_equal(covered, delta <= 0)
        assert min(s for s, _ in spans) == pytest.approx(zero_ticks[0])
    legend_texts = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
    assert any("Δ = 0" in text for text in legend_texts)


def test_dsm_without_zero_stretch_has_no_shading(runs):
    """A log cut before Δ reaches 0 (at ~0.41 s) shows no Δ = 0 shading."""
    contents = runs.truncated.contents
    _, delta = contents.series("/erg/state", "delta")
    assert delta.size and not (delta <= 0).any()
    figure = dsm([contents])
    assert not [p for ax in figure.axes for p in ax.patches if p.get_gid() == "delta_zero"]


def test_end_effector_is_forward_kinematics_of_the_log(runs):
    contents = runs.wall.contents
    x_ax, y_ax, z_ax = data_axes(end_effector([contents]))
    # the scenario's robot: the paper's Panda, hand replaced by 2.5 kg on the flange (Sec. V-A)
    robot = RobotModel(PandaDescription(hand=False, payload=Payload(2.5, [0.0, 0.0, 0.05])))
    line = one_line(z_ax, "p_e:z")
    times = np.asarray(line.get_xdata())
    expected = np.array([robot.create_data().joint_points(q)[-1][2] for q in q_nearest(contents, times)])
    np.testing.assert_allclose(line.get_ydata(), expected, atol=1e-12)
    t, q_v = contents.series("/erg/state", "q_v")
    line = one_line(x_ax, "p_e_v:x")
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_allclose(line.get_ydata(), [robot.create_data().joint_points(q)[-1][0] for q in q_v], atol=1e-12)
    assert one_line(y_ax, "p_e_r:y") is not None
    assert [ax.get_ylabel() for ax in (x_ax, y_ax, z_ax)] == ["$p_{e,x}$ (m)", "$p_{e,y}$ (m)", "$p_{e,z}$ (m)"]


def test_a_run_without_a_hand_plots_with_the_run_s_robot(tmp_path):
    """The logged robot is built as the run built it: no hand, and a payload of mass 0 kept."""
    scenario = load_scenario(short_scenario(tmp_path), ["duration=0.15", "robot.payload.mass=0"])
    assert scenario.robot.hand is False and scenario.robot.payload.mass == 0.0
    result = run_scenario(scenario, tmp_path / "out")
    data = prepare([read_log(result.log)])[0]
    run = build_world(scenario).description
    assert data.description.urdf == run.urdf  # the same links, joints and inertias
    assert data.description.hand is run.hand is False and data.description.ee_frame == run.ee_frame == "panda_link8"
    assert data.description.payload.mass == run.payload.mass == 0.0
    np.testing.assert_array_equal(data.description.payload.com, run.payload.com)
    robot = RobotModel(run)
    line = one_line(data_axes(end_effector([data]))[2], "p_e:z")
    expected = [
        robot.create_data().joint_points(q)[-1][2] for q in q_nearest(data.contents, np.asarray(line.get_xdata()))
    ]
    np.testing.assert_allclose(line.get_ydata(), expected, atol=1e-12)


def logged_robot(tmp_path, robot_yaml: str):
    """RunData of a log whose scenario's ``robot:`` block is ``robot_yaml`` (one joint state)."""
    path = tmp_path / "robot.mcap"
    log = RunLog(path, "robot", f"name: robot\nrobot:\n{robot_yaml}", None, {"ergsim": "test"})
    log.joint_state(0.0, np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7))
    log.close("completed")
    return prepare([read_log(path)])[0]


def test_the_logged_robot_takes_the_schema_s_defaults(tmp_path):
    """A hand or payload the logged scenario leaves out is the scenario schema's default (no hand,
    no payload); bad values are a LogError naming the log and the key."""
    bare = logged_robot(tmp_path, "  q0: [0, 0, 0, -1, 0, 1, 0]\n")
    assert bare.description.hand is False and bare.description.payload is None
    assert bare.description.urdf == PandaDescription(hand=False).urdf
    held = logged_robot(tmp_path, "  hand: true\n  payload: {mass: 1.5}\n")
    assert held.description.hand is True and held.description.ee_frame == "panda_hand_tcp"
    assert held.description.payload.mass == 1.5
    np.testing.assert_array_equal(held.description.payload.com, [0.0, 0.0, 0.0])
    bad = logged_robot(tmp_path, "  hand: 1\n  payload: {mass: -2}\n")
    with pytest.raises(LogError) as info:
        end_effector([bad])  # the figure that needs the robot
    assert str(info.value).splitlines() == [
        f"{tmp_path / 'robot.mcap'} (scenario metadata): robot.hand: expected true or false, got 1",
        f"{tmp_path / 'robot.mcap'} (scenario metadata): robot.payload.mass: must be >= 0, got -2",
    ]


def test_clearances_plot_the_wall_and_the_limits(runs):
    contents = runs.wall.contents
    axes = data_axes(clearances([contents]))
    wall_ax = axes[0]
    t, clearance = contents.series("/constraints/clearance", "obstacles.wall.clearance")
    _, mesh = contents.series("/constraints/clearance", "obstacles.wall.mesh_clearance")
    line = one_line(wall_ax, "clearance:wall")
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_array_equal(line.get_ydata(), clearance)
    np.testing.assert_array_equal(one_line(wall_ax, "mesh_clearance:wall").get_ydata(), mesh)
    assert not lines(wall_ax, "perceived_clearance:wall")  # a static wall: no perceived clearance
    assert wall_ax.get_ylabel() == "clearance (m)" and wall_ax.get_title(loc="left") == "wall"
    units = {ax.get_ylabel() for ax in axes[1:]}
    assert {"margin (rad)", "margin (rad/s)"} <= units
    _, speed = contents.series("/constraints/clearance", "limits.joint_velocity")
    speed_ax = next(ax for ax in axes if ax.get_ylabel() == "margin (rad/s)")
    np.testing.assert_array_equal(one_line(speed_ax, "limit:joint_velocity").get_ydata(), speed)
    for ax in axes:  # the constraint boundary on each axis
        boundary = one_line(ax, "boundary")
        assert set(boundary.get_ydata()) == {0.0}


def test_clearances_of_spheres_cylinders_and_perceived_obstacles(human_run):
    """Static sphere and cylinder, and the person's head (sphere) and arms (cylinders) as perceived:
    each obstacle's axis plots the log's true (segment), mesh and, for the person, perceived clearance."""
    contents = human_run.contents
    axes = data_axes(clearances([contents]))
    by_title = {ax.get_title(loc="left"): ax for ax in axes}
    people = ["operator_head", "operator_upper_arm", "operator_lower_arm"]
    assert list(by_title)[:5] == ["ball", "post", *people]
    for name in ["ball", "post", *people]:
        ax = by_title[name]
        t, clearance = contents.series("/constraints/clearance", f"obstacles.{name}.clearance")
        _, mesh = contents.series("/constraints/clearance", f"obstacles.{name}.mesh_clearance")
        line = one_line(ax, f"clearance:{name}")
        np.testing.assert_array_equal(line.get_xdata(), t)
        np.testing.assert_array_equal(line.get_ydata(), clearance)
        np.testing.assert_array_equal(one_line(ax, f"mesh_clearance:{name}").get_ydata(), mesh)
        if name in people:
            _, perceived = contents.series("/constraints/clearance", f"obstacles.{name}.perceived_clearance")
            assert np.isfinite(perceived).all() and not np.array_equal(perceived, clearance)  # noise and latency
            line = one_line(ax, f"perceived_clearance:{name}")
            np.testing.assert_array_equal(line.get_xdata(), t)
            np.testing.assert_array_equal(line.get_ydata(), perceived)
            assert line.get_linestyle() not in (one_line(ax, f"clearance:{name}").get_linestyle(), "None")
        else:
            assert not lines(ax, f"perceived_clearance:{name}")  # a static obstacle is seen as it is
    legend_texts = [text.get_text() for legend in clearances([contents]).legends for text in legend.get_texts()]
    assert "perceived clearance (what the ERG sees)" in legend_texts


def bar_and_error(ax: Axes, gid: str) -> tuple[float, float, float]:
    """(height, lower end, upper end) of the one bar ``gid`` and its error bar."""
    (container,) = [c for c in ax.containers if isinstance(c, BarContainer) and c.patches[0].get_gid() == gid]
    (bar,) = container.patches
    (segment,) = container.errorbar.lines[2][0].get_segments()
    (x_low, low), (x_high, high) = segment
    assert x_low == x_high == pytest.approx(bar.get_x() + bar.get_width() / 2)
    return bar.get_height(), low, high


def test_compute_time_bars_are_mean_and_histogram_is_percent(runs):
    contents = runs.wall.contents
    bars_ax, hist_ax = data_axes(compute_time([contents]))
    for part in ("nf", "prediction", "margins", "safeguard", "total"):
        _, values = contents.series("/erg/state", f"compute_ms.{part}")
        (bar,) = [p for p in bars_ax.patches if p.get_gid() == f"mean:{part}"]
        assert bar.get_height() == pytest.approx(values.mean())
        # the error bar: mean ± std (population std of the log's ticks), cut at 0 below
        height, low, high = bar_and_error(bars_ax, f"mean:{part}")
        assert high - height == pytest.approx(values.std())
        assert low == pytest.approx(max(values.mean() - values.std(), 0.0), abs=1e-12)
    assert [t.get_text() for t in bars_ax.get_xticklabels()] == ["NF", "prediction", "margins", "safeguard", "total"]
    assert bars_ax.get_ylabel() == "compute time (ms)"
    assert hist_ax.get_xlabel().endswith("(ms)")
    heights = [p for p in hist_ax.patches if p.get_gid() == "hist:total"]
    assert heights  # one step patch per log


@pytest.mark.parametrize("name", list(FIGURES))
def test_every_axis_says_its_unit(runs, name):
    """Every y axis has a unit in parentheses; every x axis has one too, on itself or on the
    bottom axis it shares x with ("t (s)"), except the categorical axis of the Fig. 14 bars."""
    figure = FIGURES[name]([runs.wall.contents])
    for ax in data_axes(figure):
        assert UNIT.search(ax.get_ylabel()), f"{name}: y label {ax.get_ylabel()!r} has no unit"
        siblings = ax.get_shared_x_axes().get_siblings(ax)
        xlabels = [other.get_xlabel() for other in siblings if other.get_xlabel()]
        if name == "compute_time" and ax.get_xticklabels() and ax.get_xticklabels()[0].get_text() == "NF":
            assert ax.get_xlabel()
            continue
        assert any(UNIT.search(label) for label in xlabels), f"{name}: no x unit for {ax.get_ylabel()!r}"
        if name in TIME_FIGURES:
            assert "t (s)" in xlabels


def event_times(contents, kind: str) -> np.ndarray:
    return np.sort([e["t"] for e in contents.messages["/events"] if e["kind"] == kind])


@pytest.mark.parametrize(
    ("run", "name"),
    [("literal", name) for name in TIME_FIGURES] + [("off", name) for name in TIME_FIGURES if name != "dsm"],
)
def test_reference_changes_and_reflexes_on_every_time_axis(runs, run, name):
    """The literal update (ERG on) and the ERG-off run both trigger reflexes after the step."""
    contents = getattr(runs, run).contents
    changes, reflexes = event_times(contents, "reference_change"), event_times(contents, "reflex")
    assert changes.size and reflexes.size
    figure = FIGURES[name]([contents])
    axes = data_axes(figure)
    assert axes
    for ax in axes:
        np.testing.assert_allclose(event_xs(ax, "reference_change"), changes)
        np.testing.assert_allclose(event_xs(ax, "reflex"), reflexes)
    legend_texts = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
    assert "reference change" in legend_texts
    assert any(text.startswith("reflex (") for text in legend_texts)


def test_erg_off_run(runs):
    contents = runs.off.contents
    assert "/erg/state" not in contents.messages or not contents.messages["/erg/state"]
    for function in (dsm, compute_time):
        with pytest.raises(NothingToPlot):
            function([contents])
    figure = joint_references([contents])
    ax = data_axes(figure)[0]
    assert not lines(ax, "q_v")
    q_r = one_line(ax, "q_r")  # rebuilt from the scenario's joint steps
    times, values = np.asarray(q_r.get_xdata()), np.asarray(q_r.get_ydata())
    assert np.allclose(values[times < 0.1], 0.0) and np.allclose(values[times >= 0.1], 0.72)
    assert "ERG off" in figure.get_suptitle()


def test_overlay_two_logs(runs):
    both = [runs.wall.contents, runs.nodsm.contents]
    for function in (joint_references, dsm, clearances):
        figure = function(both)
        ax = data_axes(figure)[0]
        gid = {"joint_references": "q", "dsm": "delta", "clearances": "clearance:wall"}[function.__name__]
        colours = {to_hex(one_line(ax, gid, label).get_color()) for label in ("plot_wall", "plot_wall_nodsm")}
        assert len(colours) == 2
        legend_texts = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
        assert "plot_wall" in legend_texts and "plot_wall_nodsm" in legend_texts
        assert "plot_wall vs plot_wall_nodsm" in figure.get_suptitle()
    # the wall term is only in the first log's DSM: its axis says so
    figure = dsm(both)
    wall_ax = next(ax for ax in data_axes(figure) if ax.get_title(loc="left").startswith("wall"))
    assert one_line(wall_ax, "term:wall", "plot_wall") and not lines(wall_ax, "term:wall", "plot_wall_nodsm")
    assert "not in the DSM of plot_wall_nodsm" in wall_ax.get_title(loc="left")


def test_same_scenario_twice_gets_two_labels(runs):
    labels = [log.label for log in prepare([runs.wall.contents, runs.wall.contents])]
    assert len(set(labels)) == 2 and all(label.startswith("plot_wall") for label in labels)


@pytest.mark.parametrize("name", list(FIGURES))
def test_titles_name_scenario_and_paper_figure(runs, name):
    title = FIGURES[name]([runs.wall.contents]).get_suptitle()
    # The comparison of safety layers has no figure in the paper: it cites the claims it checks.
    paper = r"cf\. paper Sec\. I, R5" if name == "safety_comparison" else r"cf\. paper Figs?\. \d"
    assert "plot_wall" in title and re.search(paper, title)


@pytest.mark.parametrize("name", list(FIGURES))
def test_truncated_log_plots_what_it_holds(runs, name):
    contents = runs.truncated.contents
    assert not contents.complete
    if name == "clearances" and not contents.messages.get("/constraints/clearance"):
        pytest.skip("the cut kept no clearance message")
    figure = FIGURES[name]([contents])
    assert "(cut short)" in figure.get_suptitle()
    if name in TIME_FIGURES:
        data = [line for ax in figure.axes for line in ax.get_lines() if line.get_gid() != "boundary"]
        end = max(line.get_xdata()[-1] for line in data if len(line.get_xdata()))
        full = runs.wall.contents.messages["/robot/joint_state"][-1]["t"]
        assert 0.0 < end < full
        assert figure.axes[0].get_xlim()[1] < full


def test_a_run_that_did_not_complete_says_so(runs):
    interrupted = replace(runs.wall.contents, status="interrupted")
    assert "plot_wall (interrupted)" in joint_references([interrupted]).get_suptitle()
    assert "(cut short)" not in dsm([runs.wall.contents]).get_suptitle()


def test_safety_comparison_overlays_the_least_clearance_and_the_end_effector_speed(runs):
    """One line per log on each axis: the least clearance over the obstacles and ‖Δp_e‖ / Δt."""
    logs = [runs.wall.contents, runs.off.contents]
    figure = FIGURES["safety_comparison"](logs)
    top, bottom = data_axes(figure)
    clearance = [line for line in top.get_lines() if line.get_gid() == "least_clearance"]
    speed = [line for line in bottom.get_lines() if line.get_gid() == "ee_speed"]
    assert len(clearance) == len(speed) == 2
    (wall,) = prepare([runs.wall.contents])
    least = np.nanmin([wall.clearance(name, "clearance") for name in wall.obstacle_names], axis=0)
    np.testing.assert_allclose(clearance[0].get_ydata(), least)
    points = wall.end_effector(wall.q)
    expected = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.diff(wall.t_q)
    np.testing.assert_allclose(speed[0].get_ydata(), expected)
    assert max(speed[1].get_ydata()) > max(speed[0].get_ydata())  # without the ERG the step is faster


def test_events_of_the_expect_windows_are_labelled_lines_on_every_time_axis(runs, tmp_path):
    """``--events``: the windows' ``at`` times (and labels) drawn on the logged scenario's figures."""
    windows = "[{from: 0.05, to: 0.3, at: 0.1, label: the step, max_ee_speed: 5}, {from: 0.3, to: 0.5}]"
    path = tmp_path / "plot_wall.yaml"
    path.write_text(runs.wall.contents.metadata["scenario"]["yaml"])
    result = run_scenario(load_scenario(path, ["duration=0.2", f"expect.windows={windows}"]), tmp_path / "out")
    contents = read_log(result.log)
    (log,) = prepare([contents], events=True)
    assert log.events == ((0.1, "the step"),)
    assert prepare([contents])[0].events == ()  # off by default
    for name in ("clearances", "dsm"):
        figure = FIGURES[name]([log])
        axes = data_axes(figure)
        for ax in axes:
            np.testing.assert_allclose(event_xs(ax, "event"), [0.1])
        labels = [t.get_text() for ax in axes for t in ax.texts if t.get_gid() == "event_label"]
        assert labels and set(labels) == {" 0.1 s the step"}
        assert len(labels) < len(axes)  # on the top row only
        legend_texts = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
        assert "event (expect windows' at)" in legend_texts
    drawn = plot_logs([result.log], tmp_path / "figures", figures=["dsm"], events=True)
    assert [p.name for p in drawn] == ["dsm.png"]
