"""The plant's own Panda: link inertials perturbed from the model's, and its real payload.

The ERG and PD+g keep the nominal description (:class:`~ergsim.robot.description.PandaDescription`);
the simulated robot may carry a different payload and have link inertials that differ from
the identified ones. A perturbation stays physical: every mass positive and every inertia tensor
that of a real body. It is drawn on the body's second moments of mass,
Σ = ½ tr(I) 1 − I (the covariance of its mass distribution times its mass): Σ is positive
definite exactly when I is a valid inertia tensor (positive, triangle inequality), so scaling
Σ's principal values by positive factors and rotating its axes keeps I = tr(Σ) 1 − Σ valid.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ergsim.robot.description import PandaDescription


@dataclass(frozen=True)
class LinkInertial:
    """One link's inertial: ``mass`` (kg), ``com`` (m, in the link frame) and ``inertia``
    (3×3, kg m², about the COM in the link frame)."""

    link: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


def link_inertials(urdf: str) -> list[LinkInertial]:
    """Every link of ``urdf`` with a positive mass (the inertial's origin has no rotation in
    ergsim's URDF)."""
    found = []
    for link in ET.fromstring(urdf).iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = float(_attribute(_child(inertial, "mass"), "value"))
        if mass <= 0.0:
            continue
        origin = inertial.find("origin")
        com = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()]) if origin is not None else np.zeros(3)
        i = {name: float(value) for name, value in _child(inertial, "inertia").attrib.items()}
        tensor = np.array(
            [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
        )
        found.append(LinkInertial(_attribute(link, "name"), mass, com, tensor))
    return found


def _rotation(vector: np.ndarray) -> np.ndarray:
    """The rotation matrix of the rotation vector ``vector`` (rad), Rodrigues' formula."""
    angle = float(np.linalg.norm(vector))
    if angle == 0.0:
        return np.eye(3)
    k = vector / angle
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * skew + (1.0 - np.cos(angle)) * skew @ skew


def perturb(inertial: LinkInertial, relative: float, rng: np.random.Generator) -> LinkInertial:
    """``inertial`` perturbed by about ``relative`` (a standard deviation, e.g. 0.05 for 5 %):

    - mass × exp(relative · n) (log-normal: always positive);
    - the principal second moments of Σ each × exp(relative · n), its principal axes turned by
      a rotation vector of standard deviation ``relative`` rad, and the whole × the new mass
      ratio (the same shape carries the new mass);
    - the COM moved by ``relative`` × the radius of gyration √(tr Σ / m) along each axis;

    n ~ N(0, 1), independent draws from ``rng``."""
    mass = inertial.mass * float(np.exp(relative * rng.standard_normal()))
    tensor = inertial.inertia
    second = 0.5 * np.trace(tensor) * np.eye(3) - tensor
    values, axes = np.linalg.eigh(second)
    values = np.maximum(values, 1e-12 * max(float(values.max()), 1e-12))
    values = values * np.exp(relative * rng.standard_normal(3))
    turn = _rotation(relative * rng.standard_normal(3))
    second = (mass / inertial.mass) * (turn @ axes) @ np.diag(values) @ (turn @ axes).T
    gyration = np.sqrt(np.trace(0.5 * np.trace(tensor) * np.eye(3) - tensor) / inertial.mass)
    com = inertial.com + relative * gyration * rng.standard_normal(3)
    new = np.trace(second) * np.eye(3) - second
    return LinkInertial(inertial.link, mass, com, 0.5 * (new + new.T))


def perturbed_inertials(
    description: PandaDescription, relative: float, rng: np.random.Generator
) -> tuple[LinkInertial, ...]:
    """Every link of ``description`` but the payload, perturbed by ``relative`` (:func:`perturb`),
    in the URDF's order; () for ``relative`` = 0."""
    if relative <= 0.0:
        return ()
    return tuple(
        perturb(inertial, relative, rng) for inertial in link_inertials(description.urdf) if inertial.link != "payload"
    )


@dataclass(frozen=True)
class PlantDescription(PandaDescription):
    """The simulated robot's own description: a :class:`PandaDescription` (hand, real payload)
    whose links listed in ``inertials`` carry those inertials instead of the identified ones."""

    inertials: tuple[LinkInertial, ...] = ()

    @cached_property
    def urdf(self) -> str:
        text = PandaDescription.urdf.func(self)  # type: ignore[attr-defined]
        if not self.inertials:
            return text
        root = ET.fromstring(text)
        by_name = {inertial.link: inertial for inertial in self.inertials}
        for link in root.iter("link"):
            inertial = by_name.get(_attribute(link, "name"))
            if inertial is None:
                continue
            element = _child(link, "inertial")
            _child(element, "origin").set("xyz", " ".join(repr(float(v)) for v in inertial.com))
            _child(element, "mass").set("value", repr(float(inertial.mass)))
            i = inertial.inertia
            entries = {"ixx": i[0, 0], "ixy": i[0, 1], "ixz": i[0, 2], "iyy": i[1, 1], "iyz": i[1, 2], "izz": i[2, 2]}
            for name, value in entries.items():
                _child(element, "inertia").set(name, repr(float(value)))
        return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode")


def _child(element: ET.Element, tag: str) -> ET.Element:
    """``element``'s child ``tag``, which the Panda's URDF has (ValueError if not)."""
    child = element.find(tag)
    if child is None:
        raise ValueError(f"the URDF's <{element.tag}> has no <{tag}>")
    return child


def _attribute(element: ET.Element, name: str) -> str:
    """``element``'s attribute ``name`` (ValueError if it has none)."""
    value = element.get(name)
    if value is None:
        raise ValueError(f"the URDF's <{element.tag}> has no {name}=")
    return value
