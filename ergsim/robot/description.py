"""One Panda description for both simulators: the shipped URDF, completed at run time.

The URDF in this package holds Franka's kinematics and Gaz et al.'s identified inertial
parameters. :class:`PandaDescription` fills in the collision-mesh directory of the installed
``pybullet_data`` package (meshes are not copied into this repository), optionally the Franka
Hand with fixed fingers, and a payload rigidly attached at the flange (``panda_link8``). The
same text is loaded by Pinocchio (the ERG's model) and PyBullet (the plant).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from ergsim import checks

FLANGE_FRAME = "panda_link8"
HAND_TCP_FRAME = "panda_hand_tcp"
JOINT_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))


def _mesh_dir() -> str:
    # deferred: PyBullet's data package, only where its meshes are asked for
    import pybullet_data

    path = Path(pybullet_data.getDataPath()) / "franka_panda" / "meshes" / "collision"
    if not path.is_dir():
        raise FileNotFoundError(f"Panda collision meshes not found in the pybullet_data package: {path}")
    return str(path)


@dataclass(frozen=True)
class Payload:
    """A rigid payload attached at the flange.

    Attributes:
        mass: kg, ≥ 0.
        com: centre of mass in the flange frame (panda_link8), m.
        inertia: rotational inertia about the centre of mass in the flange frame, kg m²:
            ``None`` (a point mass), ``[ixx, iyy, izz]`` or ``[ixx, iyy, izz, ixy, ixz, iyz]``.
        radius: its size, m: a sphere of this radius about the centre of mass, which is part of
            the robot's body (its collision shape, and a capsule of the ERG's body model); 0 for
            a payload of no size.
    """

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray | None = None
    radius: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", checks.nonnegative("payload.mass", self.mass))
        object.__setattr__(self, "radius", checks.nonnegative("payload.radius", self.radius))
        object.__setattr__(self, "com", checks.vector("payload.com", self.com, 3))
        object.__setattr__(
            self, "inertia", None if self.inertia is None else checks.inertia_tensor("payload.inertia", self.inertia)
        )

    def inertia_tensor(self) -> np.ndarray:
        """The 3×3 inertia tensor about the centre of mass (zeros for a point mass)."""
        return np.zeros((3, 3)) if self.inertia is None else self.inertia.copy()


@dataclass(frozen=True)
class PandaDescription:
    """Which Panda to build: with or without the Franka Hand, and with which payload.

    The paper (Sec. V-A) replaced the hand by a 2.5 kg mass tied to the flange:
    ``PandaDescription(hand=False, payload=Payload(2.5, [0, 0, 0.05]))``.
    """

    hand: bool = True
    payload: Payload | None = None

    @property
    def ee_frame(self) -> str:
        """The frame whose origin is the end-effector point p_{n+1}."""
        return HAND_TCP_FRAME if self.hand else FLANGE_FRAME

    @cached_property
    def urdf(self) -> str:
        """The complete URDF text, mesh paths absolute."""
        package = resources.files("ergsim.robot")
        template = package.joinpath("panda.urdf").read_text()
        hand = package.joinpath("panda_hand.xml").read_text() if self.hand else ""
        payload = _payload_xml(self.payload) if self.payload is not None and self.payload.mass > 0 else ""
        text = template.replace("{hand}", hand).replace("{payload}", payload)
        return text.replace("{mesh_dir}", _mesh_dir())

    def urdf_path(self) -> Path:
        """The URDF written to a per-user cache file (PyBullet loads files, not strings)."""
        text = self.urdf
        digest = hashlib.sha1(text.encode()).hexdigest()[:16]
        directory = Path(tempfile.gettempdir()) / f"ergsim-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"panda-{digest}.urdf"
        if not path.exists():
            partial = path.with_suffix(f".{os.getpid()}.tmp")
            partial.write_text(text)
            partial.replace(path)
        return path


def _payload_xml(payload: Payload) -> str:
    x, y, z = (repr(float(v)) for v in payload.com)
    i = payload.inertia_tensor()
    ixx, ixy, ixz, iyy, iyz, izz = (repr(float(v)) for v in (i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]))
    collision = ""
    if payload.radius > 0.0:
        collision = f"""
    <collision>
      <origin rpy="0 0 0" xyz="{x} {y} {z}"/>
      <geometry><sphere radius="{float(payload.radius)!r}"/></geometry>
    </collision>"""
    return f"""  <!-- Payload rigidly attached at the flange. -->
  <joint name="payload_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="{FLANGE_FRAME}"/>
    <child link="payload"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin rpy="0 0 0" xyz="{x} {y} {z}"/>
      <mass value="{float(payload.mass)!r}"/>
      <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>
    </inertial>{collision}
  </link>
"""
