"""From a validated :class:`~ergsim.scenario.Scenario` to the objects that simulate it.

Two layers, as Pinocchio's Model/Data and Drake's System/Context separate them:

- :class:`World` (:func:`build_world`) holds what a scenario fixes: the robot's description,
  limits and Pinocchio model, the static obstacles and the ERG's input and state constraints.
  It is immutable and built once; it can run any number of times.
- :class:`Episode` (:meth:`World.start`) holds one run's state: the people and their
  perception (seeded from the scenario), the pose reference's IK, the obstacles the ERG sees
  and those the metrics measure, the governor and controller with their Pinocchio scratch
  data, and the applied reference q_v the loop starts from, and the simulated robot's torque
  interface and sensing (seeded), when the scenario's ``plant:`` has them.

:func:`closed_loop` is the one place where a run's loop is assembled (run, bench, replay and
campaign all use it), and :func:`plant_for` sets up the PyBullet plant and mesh-clearance world.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ergsim import checks
from ergsim.control import PDGravity
from ergsim.erg import Governor, NavigationField
from ergsim.erg.constraints import (
    Constraint,
    EEVelocityConstraint,
    JointPositionConstraint,
    JointVelocityConstraint,
    ObstacleConstraint,
    TerminalClearanceConstraint,
    TerminalEnergyConstraint,
    TerminalJointRangeConstraint,
    TerminalSpeedConstraint,
    TerminalTorqueConstraint,
    TorqueConstraint,
)
from ergsim.erg.constraints.terminal_limits import LinearisedTail
from ergsim.erg.native import NativeGovernor, kernel_governor
from ergsim.keys import dump
from ergsim.obstacles import KINDS
from ergsim.robot import PandaDescription, PandaLimits, Payload, RobotModel
from ergsim.robot.body import Body
from ergsim.robot.perturbation import PlantDescription, perturbed_inertials
from ergsim.safety import SafetyLayer
from ergsim.scenario import PayloadSpec, PlantSpec, Scenario
from ergsim.sim.environment import Environment
from ergsim.sim.friction import JointFriction
from ergsim.sim.loop import ClosedLoop
from ergsim.sim.mesh_clearance import MeshClearance
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reference import StepReference
from ergsim.sim.sensing import Sensing
from ergsim.sim.torque_interface import TorqueInterface

if TYPE_CHECKING:
    from ergsim.safety.cbf_torque import TorqueBarrierFilter

#: Streams of the plant's seeded randomness (one generator each, from the plant's seed).
INERTIALS_STREAM, PACKETS_STREAM, SENSING_STREAM = 1, 2, 3


@dataclass(frozen=True)
class World:
    """Everything a scenario fixes, built once (immutable; :meth:`start` makes a run's state).

    Attributes:
        scenario: the validated scenario.
        description, limits, robot: the Panda (URDF, Franka's limits, Pinocchio model).
        static_obstacles: walls, spheres and cylinders (they never move).
        limit_constraints: the ERG's input and state constraints that are enabled (Sec. III-B).
        control_period: s.
        erg_every: control ticks per ERG tick (also the rate of the clearance log).
        perception_every: control ticks per perception sample.
        plant_description: the simulated robot's own description (its real payload, perturbed
            inertials); None: the model's ``description``.
        friction: the simulated joints' friction, or None.
    """

    scenario: Scenario
    description: PandaDescription
    limits: PandaLimits
    robot: RobotModel
    static_obstacles: tuple[ObstacleConstraint, ...]
    limit_constraints: tuple[Constraint, ...]
    control_period: float
    erg_every: int
    perception_every: int
    plant_description: PandaDescription | None = None
    friction: JointFriction | None = None

    @property
    def has_environment(self) -> bool:
        """Whether runs have people or a pose reference (an :class:`Environment`)."""
        return bool(self.scenario.humans) or self.scenario.reference.pose is not None

    def start(self) -> Episode:
        """A fresh run's state: seeded perception, people at their first sample, q_v = q0."""
        scenario = self.scenario
        environment = None
        if self.has_environment:
            environment = Environment(
                scenario.humans,
                scenario.perception,
                scenario.reference.pose,
                self.robot,
                self.limits.q_min,
                self.limits.q_max,
                scenario.robot.q0,
                perception_every=self.perception_every,
                seed=scenario.seed,
                control_period=self.control_period,
                kinds=KINDS,
            )
        reference: Callable[[float], np.ndarray]
        if scenario.reference.pose is not None:
            reference = environment.reference
        else:
            reference = StepReference(scenario.robot.q0, [(step.t, step.q) for step in scenario.reference.joint_steps])
        perceived = {o.name: o for o in environment.perceived_obstacles} if environment is not None else {}
        true_obstacles = (*self.static_obstacles, *(environment.true_obstacles if environment is not None else ()))
        governor = build_safety_layer(self, tuple(perceived.values()))
        torque_filter = build_torque_filter(self, tuple(perceived.values()))
        return Episode(
            world=self,
            controller=PDGravity(self.robot, scenario.robot.kp, scenario.robot.kd),
            reference=reference,
            obstacles=(*self.static_obstacles, *perceived.values()),
            true_obstacles=true_obstacles,
            perceived=perceived,
            governor=governor,
            environment=environment,
            torque_interface=build_torque_interface(scenario, self.control_period),
            sensing=build_sensing(scenario, self.control_period),
            torque_filter=torque_filter,
        )


@dataclass
class Episode:
    """One run's state, from :meth:`World.start`.

    ``obstacles`` are what the ERG avoids: the static ones and the people as perceived.
    ``true_obstacles`` are what clearances and violations are measured against: the static
    ones and the people where they really are. ``perceived`` maps a person's body part to
    its perceived obstacle (for the perceived clearances). ``torque_interface`` and ``sensing``:
    the simulated robot's (None: the command reaches the joints, the state is measured exactly).
    ``governor`` is the scenario's safety layer (the ERG, or ``safety.method``'s alternative;
    None for ``none`` and ``cbf_torque``). ``torque_filter``: the torque-level CBF between PD+g and
    the plant (``cbf_torque``), else None.
    """

    world: World
    controller: PDGravity
    reference: Callable[[float], np.ndarray]
    obstacles: tuple[ObstacleConstraint, ...]
    true_obstacles: tuple[ObstacleConstraint, ...]
    perceived: dict[str, ObstacleConstraint]
    governor: SafetyLayer | None
    environment: Environment | None = None
    torque_interface: TorqueInterface | None = None
    sensing: Sensing | None = None
    torque_filter: TorqueBarrierFilter | None = None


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
        hand=hand,
        payload=None if payload is None else Payload(payload.mass, payload.com, payload.inertia, payload.radius),
    )


def build_description(scenario: Scenario) -> PandaDescription:
    return panda_description(scenario.robot.hand, scenario.robot.payload)


def plant_seed(scenario: Scenario) -> int:
    """The seed of the plant's randomness: ``plant.seed``, else the scenario's."""
    plant = scenario.plant
    return scenario.seed if plant is None or plant.seed is None else plant.seed


def real_payload(scenario: Scenario) -> Payload | None:
    """The payload the simulated robot carries: ``plant.payload``'s keys over ``robot.payload``'s."""
    configured = scenario.robot.payload
    given = scenario.plant.payload if scenario.plant is not None else None
    if given is None:
        return None if configured is None else build_description(scenario).payload
    base = configured if configured is not None else PayloadSpec(0.0)
    return Payload(
        base.mass if given.mass is None else given.mass,
        base.com if given.com is None else given.com,
        base.inertia if given.inertia is None else given.inertia,
        base.radius,
    )


def build_plant_description(scenario: Scenario, description: PandaDescription) -> PandaDescription | None:
    """The simulated robot's description, or None when it is the model's ``description``."""
    plant = scenario.plant
    if plant is None or (plant.payload is None and plant.link_inertials.relative == 0.0):
        return None
    rng = np.random.default_rng([plant_seed(scenario), INERTIALS_STREAM])
    inertials = perturbed_inertials(description, plant.link_inertials.relative, rng)
    return PlantDescription(hand=description.hand, payload=real_payload(scenario), inertials=inertials)


def build_friction(plant: PlantSpec | None) -> JointFriction | None:
    """``plant.friction``: Gaz et al.'s model (φ given per joint replacing theirs, φ1 times the
    scale) and the viscous term; None if off."""
    if plant is None or not plant.friction.active:
        return None
    spec = plant.friction
    gaz = JointFriction.gaz2019()
    phi1 = gaz.phi1 if spec.phi1 is None else spec.phi1
    return JointFriction(
        phi1 * spec.scale if spec.model == "gaz2019" else np.zeros(7),
        gaz.phi2 if spec.phi2 is None else spec.phi2,
        gaz.phi3 if spec.phi3 is None else spec.phi3,
        spec.viscous,
    )


def build_torque_interface(scenario: Scenario, dt: float) -> TorqueInterface | None:
    """One run's torque interface (lost packets seeded), or None if ``plant.torque_interface`` is off."""
    plant = scenario.plant
    if plant is None or not plant.torque_interface.active:
        return None
    spec = plant.torque_interface
    return TorqueInterface(
        dt,
        cutoff_hz=spec.lowpass_cutoff_hz,
        rate_limit=spec.rate_limit,
        max_rate=spec.max_torque_rate,
        delay_ticks=spec.delay_ticks,
        packet_loss=spec.packet_loss,
        rng=np.random.default_rng([plant_seed(scenario), PACKETS_STREAM]),
    )


def build_sensing(scenario: Scenario, dt: float) -> Sensing | None:
    """One run's sensing (noise seeded), or None if ``plant.sensing`` is off."""
    plant = scenario.plant
    if plant is None or not plant.sensing.active:
        return None
    spec = plant.sensing
    return Sensing(
        dt,
        spec.q_noise,
        spec.quantization,
        finite_difference=spec.dq == "finite_difference",
        rng=np.random.default_rng([plant_seed(scenario), SENSING_STREAM]),
    )


def build_static_obstacles(scenario: Scenario, body: Body) -> tuple[ObstacleConstraint, ...]:
    """The constraints of ``obstacles``, kind by kind (walls, spheres, cylinders, ...), kept off
    the robot's ``body``."""
    obstacles = scenario.obstacles
    return tuple(kind.build(spec, body) for kind in KINDS.values() for spec in getattr(obstacles, kind.group, ()))


def erg_limits(scenario: Scenario, limits: PandaLimits) -> PandaLimits:
    """The limits the ERG keeps: Franka's, tightened by each term's ``margin`` (a fraction of the
    torque and speed limits; rad inside each end of the joint range) for a plant that is not the
    model (docs/terminal-limits.md). The plant's reflexes keep Franka's own."""
    erg = scenario.erg
    if not erg.enabled:
        return limits

    def kept(name: str) -> float:
        term = getattr(erg, name)
        return 1.0 - term.margin if term.enabled and term.margin else 1.0

    inside = erg.joint_position.margin if erg.joint_position.enabled and erg.joint_position.margin else 0.0
    return dataclasses.replace(
        limits,
        tau_max=limits.tau_max * kept("torque"),
        q_min=limits.q_min + inside,
        q_max=limits.q_max - inside,
        dq_max=limits.dq_max * kept("joint_velocity"),
        ee_linear_speed_max=limits.ee_linear_speed_max * kept("ee_velocity"),
        ee_angular_speed_max=limits.ee_angular_speed_max * kept("ee_velocity"),
    )


def build_limit_constraints(scenario: Scenario, limits: PandaLimits) -> list[Constraint]:
    """The ERG's input and state constraints whose ``enabled`` is true (Sec. III-B 1-3, eq. 41),
    on the limits it keeps (:func:`erg_limits`)."""
    erg = scenario.erg
    built: list[Constraint] = []
    if not erg.enabled:
        return built
    limits = erg_limits(scenario, limits)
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


def build_terminal_clearance(world: World) -> list[Constraint]:
    """Γ(q_v) over the static obstacles in the DSM, if ``clearance`` is a terminal set."""
    scenario = world.scenario
    in_dsm = [obstacle for obstacle in world.static_obstacles if obstacle.dsm]
    if "clearance" not in scenario.erg.terminal or not in_dsm:
        return []
    return [TerminalClearanceConstraint(world.robot, scenario.robot.kp, in_dsm, scenario.erg.terminal_clearance.kappa)]


def build_terminal_limits(world: World) -> list[Constraint]:
    """The terminal sets of the robot's own limits among ``erg.terminal``: Γ_q (``joint_range``)
    and the linearised tail's speed and torque bounds (``speed``, ``torque``, over one tail),
    :mod:`ergsim.erg.constraints.terminal_limits`."""
    scenario = world.scenario
    erg, limits = scenario.erg, erg_limits(scenario, world.limits)
    built: list[Constraint] = []
    if "joint_range" in erg.terminal and erg.joint_position.enabled:  # it extends that term past the horizon
        kappa = erg.terminal_joint_range.kappa
        built.append(TerminalJointRangeConstraint(limits.q_min, limits.q_max, scenario.robot.kp, kappa))
    joints, end_effector = erg.joint_velocity.enabled, erg.ee_velocity.enabled
    tail = LinearisedTail(world.robot, scenario.robot.kp, scenario.robot.kd)
    if "speed" in erg.terminal and (joints or end_effector):  # it extends those terms past the horizon
        built.append(
            TerminalSpeedConstraint(
                tail,
                limits.dq_max,
                limits.ee_linear_speed_max,
                limits.ee_angular_speed_max,
                erg.terminal_speed.kappa,
                joints=joints,
                end_effector=end_effector,
            )
        )
    if "torque" in erg.terminal and erg.torque.enabled:  # it extends that term past the horizon
        built.append(TerminalTorqueConstraint(tail, limits.tau_max, erg.terminal_torque.kappa))
    return built


def build_governor(world: World, perceived: tuple[ObstacleConstraint, ...]) -> Governor | NativeGovernor:
    """The scenario's ERG over the world's constraints and a run's perceived obstacles, computed by
    the kernel of ``erg.kernel`` (:mod:`ergsim.erg.native`; a ParameterError if ``native`` cannot run)."""
    scenario = world.scenario
    erg = scenario.erg
    governor = Governor(
        world.robot,
        scenario.robot.kp,
        scenario.robot.kd,
        [
            *world.limit_constraints,
            *build_terminal_clearance(world),
            *build_terminal_limits(world),
            *world.static_obstacles,
            *perceived,
        ],
        eta=erg.eta,
        rate=scenario.rates.erg,
        prediction_dt=erg.prediction.dt,
        prediction_steps=erg.prediction.steps,
        update=erg.update,
        max_halvings=erg.max_halvings,
        safeguard_dt=erg.safeguard_dt if erg.safeguard_dt is not None else world.control_period,
    )
    return kernel_governor(governor, erg.kernel)


def build_safety_layer(world: World, perceived: tuple[ObstacleConstraint, ...]) -> SafetyLayer | None:
    """The scenario's safety layer (``safety.method``, :mod:`ergsim.safety`) over the world's
    static obstacles and a run's perceived ones; None for ``none`` (q_v = q_r) and ``cbf_torque``
    (no governor: :func:`build_torque_filter`)."""
    scenario = world.scenario
    method = scenario.safety_method
    if method in ("none", "cbf_torque"):
        return None
    if method == "erg":
        return build_governor(world, perceived)
    # The alternatives to the ERG are imported by the runs that use them (proxsuite's QP solver
    # is not part of an ERG run's start-up).
    from ergsim.safety.cbf import BarrierFilter, BarrierQP
    from ergsim.safety.nf_only import NavigationFieldOnly
    from ergsim.safety.nominal import NominalMotion
    from ergsim.safety.ssm import SpeedSeparationMonitor, SSMParameters

    safety = scenario.safety
    rate = scenario.rates.erg
    if method == "nf_only":
        constraints = [*world.limit_constraints, *world.static_obstacles, *perceived]
        return NavigationFieldOnly(
            world.robot, NavigationField(scenario.erg.eta, constraints), safety.nf_only.delta, rate
        )
    obstacles = (*world.static_obstacles, *perceived)
    moving = [False] * len(world.static_obstacles) + [True] * len(perceived)
    nominal = NominalMotion(world.limits, safety.speed_scale, safety.acceleration_scale)
    if method == "ssm":
        parameters = SSMParameters(**dataclasses.asdict(safety.ssm))
        return SpeedSeparationMonitor(world.robot, obstacles, moving, nominal, parameters, rate)
    cbf = safety.cbf
    qp = BarrierQP(world.limits, cbf.gamma, cbf.joint_margin, cbf.max_iterations)
    return BarrierFilter(world.robot, obstacles, moving, nominal, qp, rate)


def build_torque_filter(world: World, perceived: tuple[ObstacleConstraint, ...]) -> TorqueBarrierFilter | None:
    """The torque-level CBF of ``safety.method: cbf_torque`` over the world's static obstacles and
    a run's perceived ones (:mod:`ergsim.safety.cbf_torque`), at the control rate; else None."""
    scenario = world.scenario
    if scenario.safety_method != "cbf_torque":
        return None
    from ergsim.safety.cbf_torque import TorqueBarrierFilter, TorqueBarrierParameters

    spec = scenario.safety.cbf_torque
    parameters = TorqueBarrierParameters(**dataclasses.asdict(spec))
    obstacles = (*world.static_obstacles, *perceived)
    moving = [False] * len(world.static_obstacles) + [True] * len(perceived)
    return TorqueBarrierFilter(world.robot, world.limits, obstacles, moving, parameters, scenario.rates.control)


def build_world(scenario: Scenario) -> World:
    """The immutable part of ``scenario``'s simulation; raises ParameterError for bad input
    that validation cannot see (e.g. an unphysical payload), before anything is written."""
    description = build_description(scenario)
    limits = build_limits(scenario)
    rates = scenario.rates
    robot = RobotModel(description, scenario.robot.radii)
    world = World(
        scenario=scenario,
        description=description,
        limits=limits,
        robot=robot,
        static_obstacles=build_static_obstacles(scenario, robot.body),
        limit_constraints=tuple(build_limit_constraints(scenario, limits)),
        control_period=1.0 / rates.control,
        erg_every=checks.ticks_per(rates.control, rates.erg),
        perception_every=checks.ticks_per(rates.control, rates.perception),
        plant_description=build_plant_description(scenario, description),
        friction=build_friction(scenario.plant),
    )
    if scenario.erg.enabled:
        build_governor(world, ())  # its parameter checks, once, before any run
    if scenario.safety_method not in ("erg", "none"):
        build_safety_layer(world, ())  # the same for the alternative layers
        build_torque_filter(world, ())
    return world


def plant_record(world: World) -> dict[str, str] | None:
    """The log's ``plant`` metadata record: the preset, seed and effects that are on, and the
    numbers the simulated robot ran with (JSON: the friction's φ and viscous terms, the real
    payload, the perturbed link inertials, the torque interface and sensing sections); None
    when the scenario has no ``plant:`` (the plant is the model)."""
    plant = world.scenario.plant
    if plant is None:
        return None
    record = {"preset": plant.preset, "seed": str(plant_seed(world.scenario)), "effects": ",".join(plant.effects)}
    friction = world.friction
    if friction is not None:
        record["friction"] = json.dumps(
            {name: getattr(friction, name).tolist() for name in ("phi1", "phi2", "phi3", "viscous")}
        )
    described = world.plant_description
    if described is not None and plant.payload is not None:
        payload = described.payload
        record["payload"] = json.dumps(
            None
            if payload is None
            else {"mass": payload.mass, "com": payload.com.tolist(), "inertia": payload.inertia_tensor().tolist()}
        )
    if isinstance(described, PlantDescription) and described.inertials:
        record["link_inertials"] = json.dumps(
            {
                link.link: {"mass": link.mass, "com": link.com.tolist(), "inertia": link.inertia.tolist()}
                for link in described.inertials
            }
        )
    record["torque_interface"] = json.dumps(dump(plant.torque_interface))
    record["sensing"] = json.dumps(dump(plant.sensing))
    return record


def closed_loop(episode: Episode, plant: PyBulletPlant) -> ClosedLoop:
    """The closed loop of one run: ``episode``'s governor (or torque filter), controller, reference
    and environment around ``plant``, with the scenario's ``halt_on_reflex``, q_v from q0."""
    scenario = episode.world.scenario
    return ClosedLoop(
        plant,
        episode.controller,
        episode.reference,
        episode.governor,
        halt_on_reflex=scenario.robot.halt_on_reflex,
        environment=episode.environment,
        q_v0=scenario.robot.q0,
        torque_filter=episode.torque_filter,
    )


@contextlib.contextmanager
def plant_for(episode: Episode, mesh: bool = False) -> Iterator[tuple[PyBulletPlant, MeshClearance | None]]:
    """The PyBullet plant of ``episode`` at the scenario's initial state and, with ``mesh`` and
    obstacles to measure, the :class:`MeshClearance` world of its true obstacles (else None).
    Both are disconnected on leaving, also when their setup or the body raises."""
    world = episode.world
    scenario = world.scenario
    with PyBulletPlant(
        world.plant_description or world.description,
        world.limits,
        dt=world.control_period,
        q0=scenario.robot.q0,
        dq0=scenario.robot.dq0,
        friction=world.friction,
        interface=episode.torque_interface,
        sensing=episode.sensing,
    ) as plant:
        meshes = (
            MeshClearance(world.description, list(episode.true_obstacles)) if mesh and episode.true_obstacles else None
        )
        try:
            yield plant, meshes
        finally:
            if meshes is not None:
                meshes.close()
