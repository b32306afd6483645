"""The ``plant:`` section: how the simulated robot differs from the model the ERG and PD+g use.

Everything is off by default (and a scenario without the section runs exactly as before). The
effects act on the simulated robot only; the ERG's and the controller's model stay nominal. An
example and the presets' sources are in docs/plant.md, every key in docs/scenario-reference.md.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pydantic

from ergsim.keys import Flag, Integer, NonNegative, Number, Positive, Spec, Text, Vec3, Vector, key, spec

DQ_SOURCES = ("true_state", "finite_difference")

#: The identified-model preset, each number's source in the README's "The robot is not the model".
PANDA_IDENTIFIED: dict[str, Any] = {
    "friction": {"model": "gaz2019"},  # Gaz et al. 2019, supplementary Table I
    # relative error of the link inertials: the size that gives about Gaz et al.'s torque-prediction
    # RMS error together with the friction (README)
    "link_inertials": {"relative": 0.1},
    "torque_interface": {  # libfranka's defaults for torque control, and its 1 kHz loop
        "lowpass_cutoff_hz": 100.0,
        "rate_limit": True,
        "max_torque_rate": 1000.0,
        "delay_ticks": 1,
        "packet_loss": 0.0,
    },
    "sensing": {"q_noise": [1e-5] * 7, "quantization": 0.0, "dq": "finite_difference"},  # an assumption
}
#: ``plant.preset``: the sections each preset gives (keys written in ``plant:`` replace them).
PRESETS: dict[str, dict[str, Any]] = {"ideal": {}, "panda_identified": PANDA_IDENTIFIED}

CUTOFF_WHY = " Hz (libfranka's kMaxCutoffFrequency: its filter is off from there; write null for no filter)"


@spec
class FrictionSpec(Spec):
    """Joint friction, a torque opposing motion (:class:`ergsim.sim.friction.JointFriction`):
    Gaz et al.'s model (its φ per joint, replaced where given, φ1 times ``scale``) and viscous damping."""

    model: Text(choices=("none", "gaz2019")) = key("none or gaz2019 (Gaz et al., RA-L 2019)", "none")
    scale: NonNegative = key("the factor on φ1 (the friction's height)", 1.0)
    phi1: Vector(7, ge=0) = key("Nm, per joint, instead of Gaz et al.'s φ1", None)
    phi2: Vector(7, gt=0) = key("s/rad, per joint, instead of Gaz et al.'s φ2", None)
    phi3: Vector(7) = key("rad/s, per joint, instead of Gaz et al.'s φ3", None)
    viscous: Vector(7, ge=0) = key("Nm s/rad, viscous damping per joint", (0.0,) * 7)

    @property
    def unused(self) -> tuple[str, ...]:
        """The keys given that have no effect (φ with ``model: none``): a warning each."""
        return tuple(n for n in ("phi1", "phi2", "phi3") if self.model == "none" and getattr(self, n) is not None)

    @property
    def active(self) -> bool:
        return (self.model != "none" and self.scale > 0.0) or bool(np.any(self.viscous > 0.0))


@spec
class PlantPayloadSpec(Spec):
    """The payload the real robot carries, where it differs from ``robot.payload`` (the
    configured one, which the ERG and PD+g use). A key left out is the configured payload's."""

    mass: NonNegative = key("kg", None)
    com: Vec3 = key("m, centre of mass in the flange frame", None)
    inertia: Vector((3, 6)) = key("kg m², about the COM in the flange frame (as robot.payload.inertia)", None)


@spec
class LinkInertialsSpec(Spec):
    """A seeded, physically consistent perturbation of every link's mass, COM and inertia
    (:func:`ergsim.robot.perturbation.perturb`)."""

    relative: Number(ge=0, lt=0.5, why=" (a relative standard deviation)") = key(
        "relative standard deviation of the perturbation (0.05: 5 %)", 0.0
    )


@spec
class TorqueInterfaceSpec(Spec):
    """The path of a torque command to the joints (:class:`ergsim.sim.torque_interface.TorqueInterface`):
    libfranka's low-pass, then its rate limiter, then a delay and lost packets."""

    lowpass_cutoff_hz: Number(gt=0, lt=1000, why=CUTOFF_WHY) | None = key(
        "Hz, libfranka's first-order low-pass cutoff (null: no filter)", None
    )
    rate_limit: Flag = key("libfranka's torque rate limiter", False)
    max_torque_rate: Positive = key("Nm/s, the rate limit (libfranka: 1000)", 1000.0)
    delay_ticks: Integer(ge=0) = key("control ticks between a command and the joints", 0)
    packet_loss: Number(ge=0, lt=1, why=" (a probability)") = key(
        "probability that a command is lost (the robot keeps its torque; more than 20 in a row: reflex)", 0.0
    )

    @property
    def active(self) -> bool:
        return self.lowpass_cutoff_hz is not None or self.rate_limit or self.delay_ticks > 0 or self.packet_loss > 0


@spec
class SensingSpec(Spec):
    """What PD+g and the ERG measure (:class:`ergsim.sim.sensing.Sensing`); the summary's safety
    figures stay on the true state."""

    q_noise: Vector(7, ge=0) = key("rad, standard deviation of the noise on q, per joint (seeded)", (0.0,) * 7)
    quantization: NonNegative = key("rad, the encoder step (0: none)", 0.0)
    dq: Text(choices=DQ_SOURCES) = key("true_state or finite_difference (of the measured q)", "true_state")

    @property
    def active(self) -> bool:
        return bool(np.any(self.q_noise > 0.0)) or self.quantization > 0.0 or self.dq != "true_state"


@spec
class PlantSpec(Spec):
    """How the simulated robot differs from the model (:mod:`ergsim.scenario.plant`)."""

    preset: Text(choices=tuple(PRESETS)) = key("ideal or panda_identified: the sections not given here", "ideal")
    seed: Integer(ge=0) = key("the plant's randomness (absent: the scenario's seed)", None)
    friction: FrictionSpec = key("joint friction", {})
    payload: PlantPayloadSpec = key("the real payload (absent: the configured one)", None)
    link_inertials: LinkInertialsSpec = key("perturbed link inertials", {})
    torque_interface: TorqueInterfaceSpec = key("libfranka's filter and rate limit, delay, lost packets", {})
    sensing: SensingSpec = key("measurement noise, quantisation, q̇ from q", {})

    @pydantic.model_validator(mode="before")
    @classmethod
    def _preset(cls, data: Any) -> Any:
        """The preset's sections under the given ones; ``friction: gaz2019`` for ``{model: gaz2019}``."""
        if not isinstance(data, dict):
            return data
        preset = data.get("preset", "ideal")
        data = {**copy.deepcopy(PRESETS.get(preset, {}) if isinstance(preset, str) else {}), **data}
        if isinstance(data.get("friction"), str):
            data["friction"] = {"model": data["friction"]}
        return data

    @property
    def effects(self) -> tuple[str, ...]:
        """The names of the effects that are on (none: the plant is the model)."""
        friction, interface, sensing = self.friction, self.torque_interface, self.sensing
        on = {
            "friction": friction.model != "none" and friction.scale > 0.0,
            "viscous_damping": bool(np.any(friction.viscous > 0.0)),
            "payload": self.payload is not None,
            "link_inertials": self.link_inertials.relative > 0.0,
            "lowpass": interface.lowpass_cutoff_hz is not None,
            "rate_limit": interface.rate_limit,
            "delay": interface.delay_ticks > 0,
            "packet_loss": interface.packet_loss > 0.0,
            "q_noise": bool(np.any(sensing.q_noise > 0.0)),
            "quantization": sensing.quantization > 0.0,
            "dq_finite_difference": sensing.dq == "finite_difference",
        }
        return tuple(name for name, active in on.items() if active)
