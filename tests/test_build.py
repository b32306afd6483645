"""Scenario → library objects."""

import numpy as np
import pytest

from ergsim.build import build_world, plant_for
from ergsim.erg.constraints import EEVelocityConstraint
from ergsim.obstacles.wall import WallConstraint
from ergsim.scenario import load_scenario
from tests.paths import SCENARIOS


def test_exp3_world_has_the_papers_parameters():
    world = build_world(load_scenario(SCENARIOS / "exp3_wall_with_dsm.yaml"))
    episode = world.start()
    governor = episode.governor
    names = [c.name for c in governor.constraints]
    assert names == [
        "torque",
        "joint_position",
        "joint_velocity",
        "terminal_energy",
        "terminal_clearance",
        "terminal_joint_range",
        "terminal_speed",
        "terminal_torque",
        "wall",
    ]
    assert not any(isinstance(c, EEVelocityConstraint) for c in governor.constraints)  # ee_velocity disabled
    (wall,) = episode.obstacles
    assert world.static_obstacles == (wall,) and episode.true_obstacles == (wall,)
    assert isinstance(wall, WallConstraint) and wall.dsm
    np.testing.assert_allclose(wall.normal, [np.cos(np.radians(310)), np.sin(np.radians(310)), 0.0])
    assert (wall.offset, wall.delta, wall.zeta, wall.kappa) == (0.55, 0.01, 0.25, 100.0)
    assert governor.predictor.dt == 0.002 and governor.predictor.steps == 100
    assert governor.safeguard_predictor.dt == world.control_period == 0.001
    assert governor.period == 0.01
    assert world.description.payload.mass == 2.5 and not world.description.hand


def test_erg_off_and_overrides():
    world = build_world(load_scenario(SCENARIOS / "exp1_without_erg.yaml"))
    assert world.start().governor is None
    world = build_world(load_scenario(SCENARIOS / "exp1_obstacle_free.yaml", ["erg.update=literal", "rates.erg=1000"]))
    governor = world.start().governor
    assert governor.update_mode == "literal" and governor.period == 0.001 and world.erg_every == 1


def test_terminal_sets_switch():
    path = SCENARIOS / "exp3_wall_with_dsm.yaml"
    paper = build_world(load_scenario(path, ["erg.terminal=[energy]"])).start().governor
    assert [c.name for c in paper.constraints][-2:] == ["terminal_energy", "wall"]
    clearance_only = build_world(load_scenario(path, ["erg.terminal=[clearance]"])).start().governor
    names = [c.name for c in clearance_only.constraints]
    assert "terminal_energy" not in names and "terminal_clearance" in names
    (gamma,) = [c for c in clearance_only.constraints if c.name == "terminal_clearance"]
    assert [o.name for o in gamma.obstacles] == ["wall"] and gamma.kappa == 7.5
    # An obstacle left out of the DSM is left out of the terminal set too (Exp. 2's wall).
    exp2 = build_world(load_scenario(SCENARIOS / "exp2_wall_without_dsm.yaml")).start().governor
    assert "terminal_clearance" not in [c.name for c in exp2.constraints]


def test_plant_for_sets_up_and_always_closes_plant_and_meshes():
    scenario = load_scenario(SCENARIOS / "exp3_wall_with_dsm.yaml")
    world = build_world(scenario)
    with pytest.raises(RuntimeError, match="body failed"), plant_for(world.start(), mesh=True) as (plant, mesh):
        np.testing.assert_allclose(plant.q, scenario.robot.q0, atol=1e-12)
        assert plant.dt == world.control_period == 0.001
        assert set(mesh.measure(plant.q)) == {"wall"}
        raise RuntimeError("body failed")
    assert plant.client is None and mesh.client is None  # both disconnected
    with plant_for(world.start()) as (plant, mesh):
        assert mesh is None  # meshes only when asked for
    assert plant.client is None
    free = load_scenario(SCENARIOS / "exp1_obstacle_free.yaml")
    with plant_for(build_world(free).start(), mesh=True) as (plant, mesh):
        assert mesh is None  # nothing to measure


def test_one_world_runs_many_times_with_the_same_result():
    """The world is immutable: a second run of it (people, perception noise, IK, governor) is the
    first one again, bit for bit."""
    from ergsim.simulation import simulate

    world = build_world(load_scenario(SCENARIOS / "exp6_human_follow_reference.yaml", ["duration=0.5"]))
    first, second = simulate(world).to_json(), simulate(world).to_json()
    for timing in ("wall_time_s", "realtime_factor", "erg_compute_ms"):
        first.pop(timing), second.pop(timing)
    assert first == second


def test_bench_runs_the_loop_of_run_halt_on_reflex_included():
    from ergsim.bench import bench_scenario

    scenario = load_scenario(SCENARIOS / "exp1_literal_update.yaml", ["robot.halt_on_reflex=true"])
    result = bench_scenario(scenario, duration=2.0)
    assert 0.5 < result.sim_time < 0.6  # the literal law's first step trips the torque reflex at ~0.5 s
