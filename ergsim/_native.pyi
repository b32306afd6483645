"""Types of ``ergsim._native``, the compiled ERG kernel (src/erg_kernel/bindings.cpp, nanobind).

ergsim/erg/native.py builds a :class:`Kernel` from a Python governor and is its only user; the
free geometry functions serve the parity tests and the recorder's clearances; the log queues its
joint states in a :class:`PackedBlock` and encodes its ERG-rate messages with
:class:`ErgStateEncoder` and :class:`ClearanceEncoder` (ergsim/log/writer.py). Arrays are float64:
a vector argument takes anything NumPy converts to one (shape (n,), (3,) or (3, 3)), and what
the kernel returns are new NumPy arrays. tests/erg/test_native_stub.py compares every public name
and signature here with the built module.
"""

from collections.abc import Sequence
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array: TypeAlias = NDArray[np.float64]

# -- the obstacle geometries (ergsim/obstacles/), by their Python attribute names ----------------

class Wall:
    """c·p ≤ d admissible: ``normal`` c (unit, (3,)), ``offset`` d (m)."""

    normal: Array
    offset: float
    def __init__(self, normal: ArrayLike, offset: float) -> None: ...

class Sphere:
    """A ball: ``center`` (m, (3,)), ``radius`` (m)."""

    center: Array
    radius: float
    def __init__(self, center: ArrayLike, radius: float) -> None: ...

class Cylinder:
    """The capsule about the segment ``start`` → ``end`` (m, (3,) each) of ``radius`` (m)."""

    start: Array
    end: Array
    radius: float
    def __init__(self, start: ArrayLike, end: ArrayLike, radius: float) -> None: ...

class Box:
    """A box: ``center`` (m), ``rotation`` (3×3, its axes as columns), ``half`` its half edges (m)."""

    center: Array
    rotation: Array
    half: Array
    def __init__(self, center: ArrayLike, rotation: ArrayLike, half: ArrayLike) -> None: ...

Geometry: TypeAlias = Wall | Sphere | Cylinder | Box

class Obstacle:
    """An obstacle constraint: its geometry, κ, δ, ζ (m), η and the robot's body it keeps off
    (segments ``starts[i]`` → ``ends[i]`` of the body points, their ``radii`` and the extra
    points' ``point_radii``, m)."""

    def __init__(
        self,
        geometry: Geometry,
        kappa: float,
        delta: float,
        zeta: float,
        eta: float,
        starts: Sequence[int],
        ends: Sequence[int],
        radii: ArrayLike,
        point_radii: ArrayLike,
    ) -> None: ...
    def set_wall(self, normal: ArrayLike, offset: float, /) -> None: ...
    def set_sphere(self, center: ArrayLike, radius: float, /) -> None: ...
    def set_cylinder(self, start: ArrayLike, end: ArrayLike, radius: float, /) -> None: ...
    def set_box(self, center: ArrayLike, rotation: ArrayLike, half: ArrayLike, /) -> None: ...
    def entries(self) -> int:
        """The clearances it reports: one per segment and extra point of the body."""
    def clearances(self, points: ArrayLike) -> Array:
        """Each entry's clearance (m) with the body points ``points`` (P, 3) (m)."""

def least_clearances(obstacles: Sequence[Obstacle], points: ArrayLike, out: Array) -> None:
    """Each obstacle's least clearance (m) with the body points (P, 3) into ``out`` (one per obstacle)."""

def point_segment(start: ArrayLike, end: ArrayLike, point: ArrayLike) -> tuple[float, Array]:
    """(λ, the point of the segment nearest to ``point``), as :func:`ergsim.erg.geometry.point_segment`."""

def segment_segment(
    p_start: ArrayLike, p_end: ArrayLike, t_start: ArrayLike, t_end: ArrayLike
) -> tuple[float, float, Array, Array]:
    """(λ, μ, the nearest point on p, on t), as :func:`ergsim.erg.geometry.segment_segment`."""

def segment_box(
    start: ArrayLike, end: ArrayLike, center: ArrayLike, rotation: ArrayLike, half: ArrayLike
) -> tuple[float, float, Array, Array]:
    """(λ, signed distance (m), the box's surface point, the unit direction from it), as the box kind's."""

# -- the constraint kinds (ergsim/erg/constraints/), by their Python attribute names --------------

class TorqueLimit:
    tau_max: Array
    def __init__(self, tau_max: ArrayLike) -> None: ...

class JointRange:
    q_min: Array
    q_max: Array
    delta: float
    zeta: float
    def __init__(self, q_min: ArrayLike, q_max: ArrayLike, delta: float, zeta: float) -> None: ...

class JointSpeed:
    dq_max: Array
    def __init__(self, dq_max: ArrayLike) -> None: ...

class EESpeed:
    linear_max: float
    angular_max: float
    def __init__(self, linear_max: float, angular_max: float) -> None: ...

class TerminalEnergy:
    e_term: float
    def __init__(self, e_term: float) -> None: ...

class TerminalClearance:
    obstacles: list[int]
    bounds: list[Array]
    def __init__(self, obstacles: Sequence[int], bounds: Sequence[ArrayLike]) -> None: ...

class TerminalJointRange:
    q_min: Array
    q_max: Array
    def __init__(self, q_min: ArrayLike, q_max: ArrayLike) -> None: ...

class TerminalSpeed:
    dq_max: Array
    linear_max: float
    angular_max: float
    def __init__(self, dq_max: ArrayLike, linear_max: float, angular_max: float) -> None: ...

class TerminalTorque:
    tau_max: Array
    def __init__(self, tau_max: ArrayLike) -> None: ...

class ObstacleTerm:
    obstacle: int
    def __init__(self, obstacle: int) -> None: ...

ConstraintParameters: TypeAlias = (
    TorqueLimit
    | JointRange
    | JointSpeed
    | EESpeed
    | TerminalEnergy
    | TerminalClearance
    | TerminalJointRange
    | TerminalSpeed
    | TerminalTorque
    | ObstacleTerm
)

# -- the governor ---------------------------------------------------------------------------------

class KernelParameters:
    """The governor's parameters, set by name (``NativeGovernor``): the robot's URDF text and
    end-effector frame and offset (m), the body's extra points' offsets, PD gains, η, the ERG's
    period (s), the prediction's and the safeguard's steps (s) and counts, the safeguard's switch
    and its most halvings of the step, and whether its acceptance rollout of q_r runs on a second
    thread during the main prediction when ρ_rep = 0 (the results unchanged, bit for bit)."""

    urdf: str
    ee_offset: Array
    ee_frame: int
    extra_offsets: Array
    kp: Array
    kd: Array
    eta: float
    period: float
    prediction_dt: float
    prediction_steps: int
    safeguard_dt: float
    safeguard_steps: int
    safeguarded: bool
    max_halvings: int
    speculative_safeguard: bool
    def __init__(self) -> None: ...

class PackedBlock:
    """The log's queued joint states as protobuf messages of one layout, in a buffer allocated
    once (ergsim.log.messages.PackedBlock is the Python reference): ``message`` one message's
    bytes, ``time_offset`` and ``vector_offsets`` where its time and each vector start,
    ``joints`` each vector's length, ``capacity`` the most messages, times in [0, ``max_time``) s."""

    def __init__(
        self,
        message: bytes,
        time_offset: int,
        vector_offsets: Sequence[int],
        joints: int,
        capacity: int,
        max_time: float,
    ) -> None: ...
    @property
    def size(self) -> int: ...
    @property
    def capacity(self) -> int: ...
    @property
    def joints(self) -> int: ...
    @property
    def vectors(self) -> int: ...
    @property
    def count(self) -> int: ...
    @property
    def earliest(self) -> float:
        """The first queued message's time (s); inf when empty."""
    def push(self, t: float, q: Array, dq: Array, tau_cmd: Array, tau_applied: Array) -> bool:
        """Queue a message (float64 vectors, never converted: TypeError else; ValueError for a time
        outside [0, max_time), another length, a value not finite, a full block); whether full."""
    def push_measured(
        self, t: float, q: Array, dq: Array, tau_cmd: Array, tau_applied: Array, q_measured: Array, dq_measured: Array
    ) -> bool:
        """:meth:`push` with the measured vectors (the six-vector layout)."""
    def take(self) -> list[tuple[bytes, int]]:
        """The queued messages as (bytes, log time ns), in order; the block emptied."""

class ErgStateEncoder:
    """/erg/state's message (ergsim.ErgState) as protobuf's deterministic serialisation writes it,
    for the declared ``term_names`` and ``part_names``."""

    def __init__(self, term_names: Sequence[str], part_names: Sequence[str]) -> None: ...
    def encode(
        self,
        t: float,
        q_r: Array,
        q_v: Array,
        delta: object | None,
        delta_terms: dict,
        rho_att: Array,
        rho_rep: Array,
        compute_ms: dict,
        step_fraction: object | None,
        predictions: int,
    ) -> bytes:
        """The message's bytes; values None or not finite left out. TypeError for what it does not
        take without a conversion, ValueError for a name not declared, a vector entry not finite,
        predictions outside uint32."""

class ClearanceEncoder:
    """/constraints/clearance's message (ergsim.Clearance) as protobuf's deterministic
    serialisation writes it, for the declared obstacles (``perceived_names`` among them) and limits."""

    def __init__(
        self, obstacle_names: Sequence[str], perceived_names: Sequence[str], limit_names: Sequence[str]
    ) -> None: ...
    def encode(self, t: float, obstacles: dict, limits: dict) -> bytes:
        """The message's bytes (obstacles: name → {clearance, mesh_clearance, perceived_clearance,
        delta}, each None or a float); TypeError, ValueError as ErgStateEncoder.encode."""

class Kernel:
    """The compiled ERG tick (NF, the fused DSM rollout, the safeguard) over its model of the robot."""

    def __init__(self, parameters: KernelParameters) -> None: ...
    @property
    def nq(self) -> int: ...
    @property
    def n_points(self) -> int: ...
    @property
    def workspace_allocations(self) -> int:
        """How often the workspaces were (re)allocated (none after the first tick)."""
    @property
    def speculative_used(self) -> int:
        """Ticks whose safeguard used the acceptance rollout of q_r run on the second thread."""
    @property
    def speculative_discarded(self) -> int:
        """Ticks that started that rollout and did not use it."""
    @property
    def speculative_unstarted(self) -> int:
        """Ticks that needed it before the second thread had begun it (run on the main thread)."""
    def add_obstacle(self, obstacle: Obstacle) -> int: ...
    def obstacle(self, index: int, /) -> Obstacle: ...
    def add_constraint(self, name: str, kappa: float, dsm: bool, parameters: ConstraintParameters) -> None: ...
    def dsm_names(self) -> list[str]: ...
    def body_points(self, q: ArrayLike, /) -> Array:
        """The body points at ``q`` (rad), (P, 3), m."""
    def navigation(self, q_v: ArrayLike, q_r: ArrayLike, /) -> tuple[Array, Array]:
        """(ρ_att, ρ_rep) at ``q_v`` towards ``q_r``."""
    def steady_state_margins(self, q_v: ArrayLike, /) -> Array: ...
    def tail_bounds(self, q_v: ArrayLike, q: ArrayLike, dq: ArrayLike, /) -> Array:
        """LinearisedTail.bounds: 2n + 2 entries, the speeds (rad/s, m/s) then the torques (Nm)."""
    def dsm(
        self, q: ArrayLike, dq: ArrayLike, candidates: ArrayLike, safeguard: bool = False, stop_at_zero: bool = False
    ) -> tuple[Array, Array, NDArray[np.bool_], NDArray[np.bool_]]:
        """(Δ (K,), the terms (K, m), valid (K,), stopped (K,)) for K candidate q_v (rows)."""
    def predict(self, q: ArrayLike, dq: ArrayLike, q_v: ArrayLike, safeguard: bool = False) -> dict[str, Any]:
        """The trajectory: q, dq, tau, points (N+1, P, 3), ee_twist, terminal_energy, valid, delta, terms."""
    def tick(
        self,
        q: ArrayLike,
        dq: ArrayLike,
        q_v: ArrayLike,
        q_r: ArrayLike,
        q_v_out: Array,
        terms: Array,
        rho_att: Array,
        rho_rep: Array,
        times: Array,
    ) -> tuple[float, float, int, bool]:
        """One ERG tick, the GIL released, into the caller's arrays: (Δ, step fraction, predictions, valid)."""
    def bare_rollout_ms(
        self, q: ArrayLike, dq: ArrayLike, q_v: ArrayLike, steps: int = 100, dt: float = 0.002
    ) -> float: ...
