"""The plant: a headless PyBullet simulation of the Panda under torque control.

PyBullet adds link damping and a velocity motor on every joint by default; both are switched
off here so that the plant obeys eq. (1) with the same model as Pinocchio. The commanded
torque is saturated at ±τ_max, as Franka's drives do, and Franka's reflexes are checked on
the true state at every step (:class:`~ergsim.sim.reflexes.ReflexMonitor`).

The plant can differ from the model (the scenario's ``plant:`` section, each effect off by
default): its own description (payload, perturbed inertials,
:class:`~ergsim.robot.perturbation.PlantDescription`), joint friction
(:class:`~ergsim.sim.friction.JointFriction`), Franka's torque interface
(:class:`~ergsim.sim.torque_interface.TorqueInterface`) and what is measured of it
(:class:`~ergsim.sim.sensing.Sensing`: ``q_measured``, ``dq_measured``). Without them the
measured state is the true state (the same arrays).
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from ergsim import checks
from ergsim._pybullet import pybullet
from ergsim.robot.description import JOINT_NAMES, PandaDescription
from ergsim.robot.limits import PandaLimits
from ergsim.sim.friction import JointFriction
from ergsim.sim.reflexes import Reflex, ReflexMonitor
from ergsim.sim.sensing import Sensing
from ergsim.sim.torque_interface import TorqueInterface

STANDARD_GRAVITY = 9.81


class PyBulletPlant:
    """The Panda in PyBullet (DIRECT mode), stepped at ``dt`` seconds with torque control.

    Args:
        description: which Panda (hand, payload); the same URDF the ERG's model loads.
        limits: τ_max for saturation and the limits of Franka's reflexes.
        dt: time step, s (1 ms for Franka's 1 kHz control).
        q0, dq0: initial joint positions (rad) and velocities (rad/s).
        friction: joint friction, a torque opposing motion (None: none).
        interface: the torque path from the command to the joints (None: the command, saturated).
        sensing: what the controller measures (None: the true state).

    Attributes:
        q, dq: the true joint state (rad, rad/s). q_measured, dq_measured: what is measured of it.
        last_friction: the friction torque of the last step, Nm (zeros without friction).
    """

    def __init__(
        self,
        description: PandaDescription | None = None,
        limits: PandaLimits | None = None,
        dt: float = 1e-3,
        q0: np.ndarray | None = None,
        dq0: np.ndarray | None = None,
        *,
        friction: JointFriction | None = None,
        interface: TorqueInterface | None = None,
        sensing: Sensing | None = None,
    ) -> None:
        self.friction = friction
        self.interface = interface
        self.sensing = sensing
        self.last_friction = np.zeros(7)
        self.description = description if description is not None else PandaDescription()
        self.limits = limits if limits is not None else PandaLimits()
        self._tau_min = -self.limits.tau_max
        self.dt = checks.positive("dt", dt)
        self.client = pybullet.connect(pybullet.DIRECT)
        try:
            self._setup()
        except BaseException:
            self.close()
            raise
        self.monitor = ReflexMonitor(self.limits)
        self.reset(np.zeros(7) if q0 is None else q0, dq0)

    def _setup(self) -> None:
        c = self.client
        pybullet.setGravity(0.0, 0.0, -STANDARD_GRAVITY, physicsClientId=c)
        pybullet.setTimeStep(self.dt, physicsClientId=c)
        self.body = pybullet.loadURDF(
            str(self.description.urdf_path()),
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        names = {}
        for index in range(pybullet.getNumJoints(self.body, physicsClientId=c)):
            info = pybullet.getJointInfo(self.body, index, physicsClientId=c)
            names[info[1].decode()] = index
            link_name = info[12].decode()
            names.setdefault("link:" + link_name, index)
        self.joint_indices = [names[name] for name in JOINT_NAMES]
        self.ee_link = names["link:" + self.description.ee_frame]
        self.link_indices = {name[5:]: index for name, index in names.items() if name.startswith("link:")}
        for link in [-1, *range(pybullet.getNumJoints(self.body, physicsClientId=c))]:
            pybullet.changeDynamics(
                self.body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=c
            )
        # Velocity motors are on by default with a finite force: switch them off.
        pybullet.setJointMotorControlArray(
            self.body, self.joint_indices, pybullet.VELOCITY_CONTROL, forces=[0.0] * 7, physicsClientId=c
        )

    # -- state ---------------------------------------------------------------------------
    def reset(self, q: np.ndarray, dq: np.ndarray | None = None, t: float = 0.0) -> None:
        """Put the robot at ``q`` (rad) with velocity ``dq`` (rad/s, default 0) at time ``t``."""
        q = checks.vector("q0", q, 7)
        dq = np.zeros(7) if dq is None else checks.vector("dq0", dq, 7)
        for index, qi, dqi in zip(self.joint_indices, q, dq, strict=True):
            pybullet.resetJointState(self.body, index, float(qi), float(dqi), physicsClientId=self.client)
        self._t0 = float(t)
        self.steps = 0
        if self.sensing is not None:
            self.sensing.reset()
        self._read_state()
        self.last_ee_twist = self._ee_twist

    @property
    def t(self) -> float:
        """Simulated time, s: ``t0 + steps · dt`` from the last :meth:`reset` (``t0``, default 0)
        and the number of steps since. Counting steps instead of accumulating ``t += dt``
        keeps it equal, bit for bit, to the control loop's tick time ``k · dt``, so reflex
        timestamps match tick times exactly."""
        return self._t0 + self.steps * self.dt

    def _read_state(self) -> None:
        """Read the joint state and the end-effector twist (one call each)."""
        states = pybullet.getJointStates(self.body, self.joint_indices, physicsClientId=self.client)
        self.q = np.array([s[0] for s in states])
        self.dq = np.array([s[1] for s in states])
        if self.sensing is None:
            self.q_measured, self.dq_measured = self.q, self.dq
        else:
            self.q_measured, self.dq_measured = self.sensing.measure(self.q, self.dq)
        self._ee_twist = self.ee_twist()

    def ee_twist(self) -> np.ndarray:
        """The true end-effector twist [ṗ_e, ω_e] in the base frame, m/s and rad/s (also kept,
        as of the start of the last step, in ``last_ee_twist``)."""
        state = pybullet.getLinkState(
            self.body, self.ee_link, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=self.client
        )
        return np.array((*state[6], *state[7]))

    def link_frame_positions(self) -> dict[str, np.ndarray]:
        """World positions of every link frame origin, m (ground truth for tests and logs)."""
        positions = {}
        for name, index in self.link_indices.items():
            state = pybullet.getLinkState(self.body, index, computeForwardKinematics=1, physicsClientId=self.client)
            positions[name] = np.array(state[4])
        return positions

    # -- dynamics ------------------------------------------------------------------------
    def step(self, tau_cmd: np.ndarray) -> tuple[np.ndarray, list[Reflex]]:
        """Apply ``tau_cmd`` (Nm) for one time step: through the torque interface, if any,
        saturated at ±τ_max, less the joints' friction, if any.

        Reflexes are checked on the state and command at the start of the step. Returns the
        torque the motors applied (Nm) and the reflexes that started at this step.
        """
        tau_cmd = np.asarray(tau_cmd, dtype=float)
        self.last_ee_twist = self._ee_twist  # the state now: read at the end of the last step
        t = self.t
        reflexes = self.monitor.check(t, self.q, self.dq, tau_cmd, self.last_ee_twist)
        tau_sent = tau_cmd
        if self.interface is not None:
            tau_sent, lost = self.interface.send(tau_cmd, t)
            if lost is not None:
                self.monitor.record(lost)
                reflexes.append(lost)
        # np.clip's values at a fraction of its cost
        tau = np.minimum(np.maximum(tau_sent, self._tau_min), self.limits.tau_max)
        if not math.isfinite(float(tau.sum())):  # saturated: only a NaN is left to catch
            raise FloatingPointError(f"non-finite torque command at t={t:.3f} s: {tau_cmd}")
        joint_torque = tau
        if self.friction is not None:
            self.last_friction = self.friction.torque(self.dq)
            joint_torque = tau - self.last_friction
        pybullet.setJointMotorControlArray(
            self.body,
            self.joint_indices,
            pybullet.TORQUE_CONTROL,
            forces=joint_torque.tolist(),
            physicsClientId=self.client,
        )
        pybullet.stepSimulation(physicsClientId=self.client)
        self.steps += 1
        self._read_state()
        return tau, reflexes

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """PyBullet's M(q), kg m² (for cross-checks against the ERG's model)."""
        return np.array(pybullet.calculateMassMatrix(self.body, [float(x) for x in q], physicsClientId=self.client))

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """PyBullet's g(q), Nm (inverse dynamics at rest)."""
        zeros = [0.0] * 7
        return np.array(
            pybullet.calculateInverseDynamics(
                self.body, [float(x) for x in q], zeros, zeros, physicsClientId=self.client
            )
        )

    def close(self) -> None:
        """Disconnect from PyBullet (idempotent)."""
        if getattr(self, "client", None) is not None:
            with contextlib.suppress(pybullet.error):
                pybullet.disconnect(physicsClientId=self.client)
            self.client = None

    def __enter__(self) -> PyBulletPlant:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()
