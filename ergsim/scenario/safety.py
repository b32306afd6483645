"""The ``safety`` section: which safety layer shapes the applied reference q_v (:mod:`ergsim.safety`).

Each method's parameters are a subsection of its name, every key with a default, so ``--set
safety.method=ssm`` is a complete scenario; ``none`` is what ``erg.enabled: false`` means (q_v =
q_r). ``cbf_torque`` filters the torque between PD + g and the robot instead of shaping q_v.
"""

from __future__ import annotations

from collections.abc import Iterator

from ergsim.keys import Flag, Integer, KeyPath, Number, Positive, Spec, Text, key, spec

#: The safety layers a scenario can choose (:data:`ergsim.safety.METHODS` builds them).
METHODS = ("erg", "nf_only", "ssm", "cbf", "cbf_torque", "none")


@spec
class NFOnlySpec(Spec):
    """The navigation field alone, q̇_v = ρ(q_v, q_r) Δ_0 (:mod:`ergsim.safety.nf_only`)."""

    delta: Positive = key(
        "rad/s, the constant Δ_0 in place of the DSM: the speed of q_v along the unit attraction "
        "(default 1: under half of Franka's joint speed limits; the ERG's median rate of q_v on Exp. 3 is 0.7)",
        1.0,
    )


@spec
class SSMSpec(Spec):
    """Speed and separation monitoring, ISO/TS 15066 5.5.4 (:mod:`ergsim.safety.ssm`)."""

    reaction_time: Positive = key(
        "s, T_r: from a person's motion to the robot starting to brake (ssm_safety's default 0.15)", 0.15
    )
    deceleration: Positive = key(
        "m/s², a: the robot's braking deceleration towards a person (assumed; Franka's published "
        "Cartesian limit is 13 m/s², PD + g brakes less hard)",
        2.5,
    )
    intrusion: Number(ge=0) = key(
        "m, C: intrusion distance of a body part beyond the tracked shape (ISO 13855; 0.05: the hand "
        "and fingers past the tracked forearm)",
        0.05,
    )
    sensing_uncertainty: Number(ge=0) = key("m, Z_d: the person's position uncertainty", 0.01)
    robot_uncertainty: Number(ge=0) = key("m, Z_r: the robot's position uncertainty (also for static obstacles)", 0.01)
    human_speed: Positive | None = key(
        "m/s, v_h of a person towards the robot; null: measured from perception (ISO 13855's "
        "1.6 m/s when it is not measured)",
        None,
    )


@spec
class CBFSpec(Spec):
    """The control-barrier-function QP filter (:mod:`ergsim.safety.cbf`)."""

    gamma: Positive = key("1/s, γ: the barrier's decay rate, ḣ ≥ −γ h", 5.0)
    joint_margin: Number(ge=0) = key("rad, the joint-range barrier's margin from q_min and q_max", 0.1)
    max_iterations: Integer(ge=1) = key(
        "proxsuite's iteration limit per QP (not solved: infeasible); a feasible QP of this size takes under 10",
        100,
    )


@spec
class CBFTorqueSpec(Spec):
    """The torque-level CBF filter between PD + g and the robot (:mod:`ergsim.safety.cbf_torque`)."""

    alpha1: Positive = key("1/s, α₁ of the second-order barriers ḧ + α₁ ḣ + α₀ h ≥ 0 (collisions, joint range)", 20.0)
    alpha0: Positive = key("1/s², α₀ of the same (alpha1² ≥ 4 alpha0: real roots, no overshoot)", 100.0)
    velocity_rate: Positive = key("1/s, γ_v of the first-order joint and end-effector speed barriers", 50.0)
    joint_margin: Number(ge=0) = key("rad, the joint-range barriers' margin from q_min and q_max", 0.05)
    speed_margin: Number(ge=0, lt=1) = key(
        "the share of Franka's joint and end-effector speed limits the speed barriers keep free", 0.05
    )
    ee_speed: Flag = key("whether the end-effector linear and angular speed barriers are on", True)
    acceleration_scale: Positive | None = key(
        "the share of Franka's joint acceleration limits q̈_max the filtered motion keeps (null: none)", 1.0
    )
    torque_rate: Positive | None = key(
        "Nm/s, the most τ may change per second (libfranka's rate limiter: 1000); null: no such bound", 1000.0
    )
    max_iterations: Integer(ge=1) = key(
        "proxsuite's iteration limit per QP (not solved: the relaxed QP's least-violation torque)", 100
    )

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        if self.alpha1**2 < 4.0 * self.alpha0:
            bound = f"must be at most alpha1²/4 = {self.alpha1**2 / 4:g} (got {self.alpha0:g})"
            yield ("alpha0",), f"{bound}: with complex roots the barrier overshoots below 0"


@spec
class SafetySpec(Spec):
    """The safety layer between q_r and PD + g."""

    method: Text(choices=METHODS) = key("erg, nf_only, ssm, cbf, cbf_torque or none (q_v = q_r)", "erg")
    speed_scale: Positive = key("SSM and CBF: the nominal motion's joint speeds as a share of Franka's limits", 0.5)
    acceleration_scale: Positive = key(
        "SSM and CBF: the nominal motion's joint accelerations as a share of Franka's limits", 0.25
    )
    nf_only: NFOnlySpec = key("the navigation field alone", {})
    ssm: SSMSpec = key("speed and separation monitoring", {})
    cbf: CBFSpec = key("the CBF-QP filter", {})
    cbf_torque: CBFTorqueSpec = key("the torque-level CBF filter", {})

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        for name in ("speed_scale", "acceleration_scale"):
            value = getattr(self, name)
            if value > 1.0:
                yield (name,), f"must be at most 1 (a share of Franka's limits), got {value:g}"
