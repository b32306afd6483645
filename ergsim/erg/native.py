"""The compiled ERG kernel behind the governor's interface: one method, two implementations.

:class:`ergsim.erg.governor.Governor` (with its constraint classes) is the reference: it is
where the method is explained and it is what the tests call the oracle. ``ergsim._native``
(C++ and Pinocchio's C++ API, ``src/erg_kernel/``) computes the same tick — the navigation
field (13)-(30), the prediction (31)-(32) with every constraint's margin fused into the rollout
(34)-(42), Δ (43), the safeguard's halvings — with the GIL released, from preallocated
workspaces. :class:`NativeGovernor` builds that kernel from a Python governor (its parameters
and its constraints, which must all have a compiled twin) and answers :meth:`update` with the
same :class:`GovernorStep`; tests/erg/test_native.py checks both agree to 1e-9.

Which kernel runs is the scenario's ``erg.kernel``: ``auto`` (native where it is built),
``native`` (an error where it is not) or ``python``. :func:`resolve_kernel` decides once per
process and says so on stderr when ``auto`` falls back.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ergsim._compiled import native_module, unavailable_reason
from ergsim.erg.constraints import Constraint, ObstacleConstraint
from ergsim.erg.governor import Governor, GovernorStep
from ergsim.errors import ParameterError

KERNELS = ("auto", "native", "python")
#: The obstacle kinds the compiled kernel has (their ``kind``).
NATIVE_OBSTACLE_KINDS = ("wall", "sphere", "cylinder", "box")
#: The other constraints it has, by ``kind``.
NATIVE_CONSTRAINT_KINDS = (
    "torque",
    "joint_position",
    "joint_velocity",
    "ee_velocity",
    "terminal_energy",
    "terminal_clearance",
    "terminal_joint_range",
    "terminal_speed",
    "terminal_torque",
)
#: The order of ``Kernel.tick``'s times, the keys of GovernorStep.compute_ms.
TIME_PARTS = ("nf", "prediction", "margins", "dsm", "safeguard", "total")

_told = False
_fallback: str | None = None  # why the last auto resolution ran the Python kernel


class NativeUnsupported(Exception):
    """The governor has something the compiled kernel does not (a constraint without a twin)."""


def resolve_kernel(requested: str, governor: Governor | None = None) -> str:
    """``native`` or ``python`` for a scenario's ``erg.kernel``; raises ParameterError (key
    ``erg.kernel``) if ``native`` is asked for and cannot run. ``auto`` falls back to the Python
    kernel with one message on stderr per process."""
    global _told, _fallback
    if requested not in KERNELS:
        raise ParameterError("erg.kernel", f"must be one of {', '.join(KERNELS)}, got {requested!r}")
    if requested == "python":
        return "python"
    reason = unavailable_reason()
    if reason is None and governor is not None:
        try:
            check_supported(governor)
        except NativeUnsupported as error:
            reason = str(error)
    if reason is None:
        return "native"
    if requested == "native":
        raise ParameterError("erg.kernel", f"native was asked for, but {reason}")
    _fallback = reason
    if not _told:
        _told = True
        print(f"using the Python ERG kernel: {reason}", file=sys.stderr)
    return "python"


def kernel_metadata(requested: str, ran: str) -> dict[str, str]:
    """What a run's log records about its ERG kernel: ``erg_kernel`` (native, python or none) and,
    when ``auto`` ran the Python kernel, ``erg_kernel_fallback`` (why)."""
    record = {"erg_kernel": ran}
    if requested == "auto" and ran == "python" and _fallback is not None:
        record["erg_kernel_fallback"] = _fallback
    return record


def check_supported(governor: Governor) -> None:
    """Raise :class:`NativeUnsupported` if a constraint of ``governor`` has no compiled twin."""
    for constraint in governor.constraints:
        if isinstance(constraint, ObstacleConstraint):
            if constraint.kind not in NATIVE_OBSTACLE_KINDS:
                raise NativeUnsupported(f"the obstacle kind {constraint.kind!r} ({constraint.name}) is not compiled")
        elif constraint.kind not in NATIVE_CONSTRAINT_KINDS:
            raise NativeUnsupported(f"the constraint kind {constraint.kind!r} ({constraint.name}) is not compiled")


def _body_arrays(obstacle: ObstacleConstraint, n_points: int) -> tuple[list[int], list[int], np.ndarray, np.ndarray]:
    body = obstacle.body_for(np.zeros((n_points, 3)))
    return [int(i) for i in body.starts], [int(i) for i in body.ends], np.array(body.radii), np.array(body.point_radii)


def compiled_geometry(obstacle: ObstacleConstraint) -> Any:
    """The kernel's struct for an obstacle's current geometry (``Wall``, ``Sphere``, ``Cylinder``,
    ``Box``: the Python attributes by name)."""
    native = native_module()
    kind = obstacle.kind
    o: Any = obstacle  # read by its kind's attributes: the kinds' classes live above this layer
    if kind == "wall":
        return native.Wall(normal=o.normal, offset=o.offset)
    if kind == "sphere":
        return native.Sphere(center=o.center, radius=o.radius)
    if kind == "cylinder":
        return native.Cylinder(start=o.start, end=o.end, radius=o.radius)
    if kind == "box":
        return native.Box(center=o.center, rotation=o.rotation, half=o.half)
    raise NativeUnsupported(f"the obstacle kind {kind!r} is not compiled")  # pragma: no cover - check_supported


def compiled_obstacle(obstacle: ObstacleConstraint, n_points: int) -> Any:
    """The kernel's twin of an obstacle constraint (its geometry, κ, δ, ζ, η and body)."""
    native = native_module()
    starts, ends, radii, point_radii = _body_arrays(obstacle, n_points)
    return native.Obstacle(
        compiled_geometry(obstacle),
        kappa=obstacle.kappa,
        delta=obstacle.delta,
        zeta=obstacle.zeta,
        eta=obstacle.eta,
        starts=starts,
        ends=ends,
        radii=radii,
        point_radii=point_radii,
    )


def sync_obstacle(obstacle: ObstacleConstraint, compiled: Any) -> None:
    """Copy an obstacle's current geometry (people's parts move every tick) to its twin."""
    kind = obstacle.kind
    o: Any = obstacle  # read by its kind's attributes: the kinds' classes live above this layer
    if kind == "wall":
        compiled.set_wall(o.normal, o.offset)
    elif kind == "sphere":
        compiled.set_sphere(o.center, o.radius)
    elif kind == "cylinder":
        compiled.set_cylinder(o.start, o.end, o.radius)
    elif kind == "box":
        compiled.set_box(o.center, o.rotation, o.half)
    else:  # pragma: no cover - check_supported refuses it first
        raise NativeUnsupported(f"the obstacle kind {kind!r} is not compiled")


def kernel_parameters(reference: Governor, speculative_safeguard: bool = True) -> Any:
    """The kernel's ``KernelParameters`` of a Python governor, field by field; and
    ``speculative_safeguard`` (the compiled kernel's alone, see :class:`NativeGovernor`)."""
    native = native_module()
    robot = reference.robot
    predictor, safeguard = reference.predictor, reference.safeguard_predictor
    parameters = native.KernelParameters()
    parameters.urdf = robot.description.urdf
    parameters.ee_offset = np.array(robot.ee_offset[:3, 3])
    parameters.ee_frame = int(robot.ee_frame_id)
    parameters.extra_offsets = np.array(robot.body.extra_offsets, dtype=float).reshape(-1, 3)
    parameters.kp = np.array(predictor.kp, dtype=float)
    parameters.kd = np.array(predictor.kd, dtype=float)
    parameters.eta = reference.navigation.eta
    parameters.period = reference.period
    parameters.prediction_dt = predictor.dt
    parameters.prediction_steps = predictor.steps
    parameters.safeguard_dt = safeguard.dt
    parameters.safeguard_steps = safeguard.steps
    parameters.safeguarded = reference.update_mode == "safeguarded"
    parameters.max_halvings = reference.max_halvings
    parameters.speculative_safeguard = speculative_safeguard
    return parameters


def compiled_parameters(constraint: Constraint, obstacles: dict[int, int]) -> Any:
    """The kernel's struct of a constraint's parameters (by the Python attributes' names);
    ``obstacles`` maps each obstacle constraint (its id) to its index in the kernel."""
    native = native_module()
    c: Any = constraint  # read by its kind's attributes
    if isinstance(c, ObstacleConstraint):
        return native.ObstacleTerm(obstacle=obstacles[id(c)])
    kind = c.kind
    if kind == "torque":
        return native.TorqueLimit(tau_max=c.tau_max)
    if kind == "joint_position":
        return native.JointRange(q_min=c.q_min, q_max=c.q_max, delta=c.delta, zeta=c.zeta)
    if kind == "joint_velocity":
        return native.JointSpeed(dq_max=c.dq_max)
    if kind == "ee_velocity":
        return native.EESpeed(linear_max=c.linear_max, angular_max=c.angular_max)
    if kind == "terminal_energy":
        return native.TerminalEnergy(e_term=c.e_term)
    if kind == "terminal_clearance":
        missing = [o.name for o in c.obstacles if id(o) not in obstacles]
        if missing:
            raise NativeUnsupported(f"{c.name}: its obstacles {missing} are not the governor's")
        return native.TerminalClearance(
            obstacles=[obstacles[id(o)] for o in c.obstacles], bounds=[c.bounds(o) for o in c.obstacles]
        )
    if kind == "terminal_joint_range":
        return native.TerminalJointRange(q_min=c.q_min, q_max=c.q_max)
    if kind == "terminal_speed":
        return native.TerminalSpeed(dq_max=c.dq_max, linear_max=c.linear_max, angular_max=c.angular_max)
    if kind == "terminal_torque":
        return native.TerminalTorque(tau_max=c.tau_max)
    raise NativeUnsupported(f"the constraint kind {kind!r} ({c.name}) is not compiled")  # pragma: no cover


class NativeGovernor:
    """:meth:`Governor.update` computed by the compiled kernel, for ``reference``'s parameters and
    constraints (the Python governor stays the reference and answers everything else).

    The obstacles' geometry is copied to the kernel before every tick (the people's perceived
    parts move); nothing else crosses the boundary.

    ``speculative_safeguard`` (default on): when ρ_rep = 0 at q_v, the safeguard's acceptance
    rollout of q_r (its full step's candidate whatever Δ is) runs on the kernel's second thread
    during the main prediction, and is used only if the safeguard's first rollout is for a q_v
    bitwise equal to q_r. The tick's results are those without it, bit for bit
    (tests/erg/test_speculative.py); :attr:`speculation` counts how often it served.
    """

    kernel_name = "native"

    def __init__(self, reference: Governor, speculative_safeguard: bool = True) -> None:
        check_supported(reference)
        native = native_module()
        if native is None:
            raise NativeUnsupported(unavailable_reason() or "the compiled kernel is not available")
        self.reference = reference
        robot = reference.robot
        self.kernel = native.Kernel(kernel_parameters(reference, speculative_safeguard))
        if self.kernel.nq != robot.nq:
            raise NativeUnsupported(f"the kernel's model has {self.kernel.nq} joints, the robot {robot.nq}")
        n_points = self.kernel.n_points
        self.obstacles: list[tuple[ObstacleConstraint, Any]] = []
        index: dict[int, int] = {}
        for constraint in reference.constraints:
            if isinstance(constraint, ObstacleConstraint):
                index[id(constraint)] = self.kernel.add_obstacle(compiled_obstacle(constraint, n_points))
                self.obstacles.append((constraint, self.kernel.obstacle(index[id(constraint)])))
        for c in reference.constraints:
            self.kernel.add_constraint(c.name, c.kappa, c.dsm, compiled_parameters(c, index))
        self.names = list(self.kernel.dsm_names())
        if self.names != [c.name for c in reference.dsm_constraints]:  # pragma: no cover - a construction bug
            raise NativeUnsupported("the kernel's DSM constraints differ from the governor's")
        n = robot.nq
        self._q_v = np.zeros(n)
        self._terms = np.zeros(len(self.names))
        self._rho_att = np.zeros(n)
        self._rho_rep = np.zeros(n)
        self._times = np.zeros(len(TIME_PARTS))

    @property
    def speculation(self) -> dict[str, int]:
        """The speculative acceptance rollouts so far: ticks that ``used`` one, ticks that
        ``discarded`` one (the safeguard's first rollout was for another q_v, or there was none)
        and ticks that needed one the worker had not begun (``unstarted``: run on the main
        thread)."""
        kernel = self.kernel
        return {
            "used": int(kernel.speculative_used),
            "discarded": int(kernel.speculative_discarded),
            "unstarted": int(kernel.speculative_unstarted),
        }

    def __getattr__(self, name: str) -> Any:
        """Everything but :meth:`update` is the reference governor's (parameters, constraints)."""
        return getattr(self.reference, name)

    def sync(self) -> None:
        """Copy every obstacle's current geometry to the kernel."""
        for obstacle, compiled in self.obstacles:
            sync_obstacle(obstacle, compiled)

    def update(self, q: np.ndarray, dq: np.ndarray, q_v: np.ndarray, q_r: np.ndarray) -> GovernorStep:
        """One ERG tick, as :meth:`Governor.update` (the step's ``prediction`` is None: the
        compiled rollout keeps no trajectory; ``prediction_valid`` says whether it was valid)."""
        self.sync()
        delta, fraction, predictions, valid = self.kernel.tick(
            np.asarray(q, dtype=float),
            np.asarray(dq, dtype=float),
            np.asarray(q_v, dtype=float),
            np.asarray(q_r, dtype=float),
            self._q_v,
            self._terms,
            self._rho_att,
            self._rho_rep,
            self._times,
        )
        return GovernorStep(
            q_v=self._q_v.copy(),
            delta=float(delta),
            terms=dict(zip(self.names, self._terms.tolist(), strict=True)),
            rho_att=self._rho_att.copy(),
            rho_rep=self._rho_rep.copy(),
            step_fraction=float(fraction),
            predictions=int(predictions),
            compute_ms=dict(zip(TIME_PARTS, self._times.tolist(), strict=True)),
            prediction=None,
            prediction_valid=bool(valid),
        )


def kernel_governor(governor: Governor, requested: str) -> Governor | NativeGovernor:
    """The governor that runs for a scenario's ``erg.kernel``: ``governor`` itself (python) or
    its compiled twin (native)."""
    if resolve_kernel(requested, governor) == "native":
        return NativeGovernor(governor)
    return governor
