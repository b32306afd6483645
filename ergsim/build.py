"""From a validated :class:`~ergsim.scenario.Scenario` to the library objects that simulate it."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from ergsim import checks
from ergsim.control import PDGravity
from ergsim.erg import Governor
from ergsim.erg.constraints import (
    Constraint,
    CylinderConstraint,
    EEVelocityConstraint,
    JointPositionConstraint,
    JointVelocityConstraint,
    ObstacleConstraint,
    SphereConstraint,
    TerminalClearanceConstraint,
    TerminalEnergyConstraint,
    TorqueConstraint,
    WallConstraint,
)
from ergsim.robot import PandaDescription, PandaLimits, Payload, RobotModel
from ergsim.scenario import CylinderSpec, PayloadSpec, Scenario, SphereSpec, WallSpec
from ergsim.sim.environment import Environment
from ergsim.sim.mesh_clearance import MeshClearance
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reference import StepReference


@dataclass
class World:
    """Everything a run needs, built once from a scenario.

    ``obstacles`` are what the ERG avoids: the static ones and the people as perceived.
    ``true_obstacles`` are what clearances and violations are measured against: the static
    ones and the people where they really are. ``perceived`` maps a person's body part to
    its perceived obstacle (for the perceived clearances).
    """

    description: PandaDescription
    limits: PandaLimits
    robot: RobotModel
    controller: PDGravity
    reference: Callable[[float], np.ndarray]
    obstacles: list[ObstacleConstraint]
    true_obstacles: list[ObstacleConstraint]
    perceived: dict[str, ObstacleConstraint]
    governor: Governor | None
    control_period: float
    environment: Environment | None = None


def build_limits(scenario: Scenario) -> PandaLimits:
    spec = scenario.robot.limits
    return PandaLimits(
        tau_max=spec.tau_max,
        q_min=spec.q_min,
        q_max=spec.q_max,
        dq_max=spec.dq_max,
        ee_linear_speed_max=spec.ee_linear_speed_max,
        ee_angular_speed_max=spec.ee_angular_speed_max,
    )


def panda_description(hand: bool, payload: PayloadSpec | None) -> PandaDescription:
    """The Panda with or without the hand and with the scenario's ``payload`` (or none)."""
    return PandaDescription(
        hand=hand, payload=None if payload is None else Payload(payload.mass, payload.com, payload.inertia)
    )


def build_description(scenario: Scenario) -> PandaDescription:
    return panda_description(scenario.robot.hand, scenario.robot.payload)


def build_obstacle(spec: WallSpec | SphereSpec | CylinderSpec) -> ObstacleConstraint:
    common = {"kappa": spec.kappa, "delta": spec.delta, "zeta": spec.zeta, "eta": spec.eta, "dsm": spec.dsm}
    if isinstance(spec, WallSpec):
        return WallConstraint(spec.name, spec.normal, spec.d, **common)
    if isinstance(spec, SphereSpec):
        return SphereConstraint(spec.name, spec.center, spec.radius, **common)
    return CylinderConstraint(spec.name, spec.p0, spec.p1, spec.radius, **common)


def build_limit_constraints(scenario: Scenario, limits: PandaLimits) -> list[Constraint]:
    """The ERG's input and state constraints whose ``enabled`` is true (Sec. III-B 1-3, eq. 41)."""
    erg = scenario.erg
    built: list[Constraint] = []
    if erg.torque.enabled:
        built.append(TorqueConstraint(limits.tau_max, erg.torque.kappa))
    if erg.joint_position.enabled:
        term = erg.joint_position
        built.append(JointPositionConstraint(limits.q_min, limits.q_max, term.kappa, term.delta, term.zeta))
    if erg.joint_velocity.enabled:
        built.append(JointVelocityConstraint(limits.dq_max, erg.joint_velocity.kappa))
    if erg.ee_velocity.enabled:
        built.append(
            EEVelocityConstraint(limits.ee_linear_speed_max, limits.ee_angular_speed_max, erg.ee_velocity.kappa)
        )
    if erg.terminal_energy.enabled and "energy" in erg.terminal:
        built.append(TerminalEnergyConstraint(erg.terminal_energy.e_term, erg.terminal_energy.kappa))
    return built


def build_terminal_clearance(
    scenario: Scenario, robot: RobotModel, static: list[ObstacleConstraint]
) -> list[Constraint]:
    """Γ(q_v) over the static obstacles in the DSM, if ``clearance`` is a terminal set."""
    in_dsm = [obstacle for obstacle in static if obstacle.dsm]
    if "clearance" not in scenario.erg.terminal or not in_dsm:
        return []
    return [TerminalClearanceConstraint(robot, scenario.robot.kp, in_dsm, scenario.erg.terminal_clearance_kappa)]


def build_world(scenario: Scenario) -> World:
    """The robot, controller, reference, obstacles and (if enabled) the governor of ``scenario``."""
    description = build_description(scenario)
    limits = build_limits(scenario)
    robot = RobotModel(description)
    controller = PDGravity(robot, scenario.robot.kp, scenario.robot.kd)
    static = [build_obstacle(spec) for spec in scenario.obstacles.all]
    control_period = 1.0 / scenario.rates.control
    environment = None
    reference: Callable[[float], np.ndarray]
    if scenario.humans or scenario.reference.pose is not None:
        environment = Environment(
            scenario.humans,
            scenario.perception,
            scenario.reference.pose,
            robot,
            limits.q_min,
            limits.q_max,
            scenario.robot.q0,
            perception_every=checks.ticks_per(scenario.rates.control, scenario.rates.perception),
            seed=scenario.seed,
        )
    if scenario.reference.pose is not None:
        reference = environment.reference
    else:
        reference = StepReference(scenario.robot.q0, [(step.t, step.q) for step in scenario.reference.joint_steps])
    perceived = {o.name: o for o in environment.perceived_obstacles} if environment is not None else {}
    obstacles = [*static, *perceived.values()]
    true_obstacles = [*static, *(environment.true_obstacles if environment is not None else [])]
    governor = None
    if scenario.erg.enabled:
        erg = scenario.erg
        governor = Governor(
            robot,
            scenario.robot.kp,
            scenario.robot.kd,
            [
                *build_limit_constraints(scenario, limits),
                *build_terminal_clearance(scenario, robot, static),
                *obstacles,
            ],
            eta=erg.eta,
            rate=scenario.rates.erg,
            prediction_dt=erg.prediction.dt,
            prediction_steps=erg.prediction.steps,
            update=erg.update,
            max_halvings=erg.max_halvings,
            safeguard_dt=erg.safeguard_dt if erg.safeguard_dt is not None else control_period,
        )
        governor.reset(np.array(scenario.robot.q0))
    return World(
        description,
        limits,
        robot,
        controller,
        reference,
        obstacles,
        true_obstacles,
        perceived,
        governor,
        control_period,
        environment,
    )


@contextlib.contextmanager
def plant_for(
    scenario: Scenario, world: World, mesh: bool = False
) -> Iterator[tuple[PyBulletPlant, MeshClearance | None]]:
    """The PyBullet plant of ``world`` at the scenario's initial state and, with ``mesh`` and
    obstacles to measure, the :class:`MeshClearance` world of its true obstacles (else None).
    Both are disconnected on leaving, also when their setup or the body raises."""
    with PyBulletPlant(
        world.description, world.limits, dt=world.control_period, q0=scenario.robot.q0, dq0=scenario.robot.dq0
    ) as plant:
        meshes = MeshClearance(world.description, world.true_obstacles) if mesh and world.true_obstacles else None
        try:
            yield plant, meshes
        finally:
            if meshes is not None:
                meshes.close()
