"""Capsules that cover the real Panda: the ``panda`` set of ``robot.link_radii``.

Each segment p_i → p_{i+1} of the ERG's model gets the least radius such that the collision
meshes of the links it stands for lie inside its capsule (the points within that radius of the
segment), for the meshes that the installed ``pybullet_data`` ships — the same ones PyBullet's
mesh clearances are measured on.

Which links a segment stands for: link k (its frame at joint k) carries both p_k and p_{k+1}, so
segment k is rigid with it; some links are covered more tightly by a neighbouring segment (the
forearm, link 5, by the elbow-to-wrist segment 4, about whose line joint 5 turns it). So every
link is given to the segment that covers it with the least radius over sampled configurations,
and a segment's radius is the largest its links need, plus :data:`MARGIN`, rounded up to the
millimetre. With the hand, the hand and its fingers are links too (on the last segment, p7 → the
tool centre point). The base (link 0) is not covered: it does not move, and the paper's model has
no segment below joint 1.

``python -m ergsim.robot.capsules`` recomputes the radii from the meshes and prints them with the
table of every link against every segment; :data:`PANDA_LINK_RADII` holds the result, and a test
recomputes it, so a change of the meshes shows up.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from ergsim.robot.description import PandaDescription, _mesh_dir
from ergsim.robot.limits import PandaLimits
from ergsim.robot.model import RobotModel

#: The radii (m) of the 7 segments p1→p2 … p7→p8, without the hand (``flange``, p8 the flange)
#: and with it (``hand``, p8 the tool centre point): written by ``python -m ergsim.robot.capsules``.
PANDA_LINK_RADII: dict[str, tuple[float, ...]] = {
    "flange": (0.201, 0.131, 0.135, 0.132, 0.0, 0.085, 0.092),
    "hand": (0.201, 0.131, 0.135, 0.132, 0.0, 0.085, 0.105),
}
#: Added to the largest vertex distance found, m: covers configurations between the samples.
MARGIN = 0.001
#: Configurations sampled (uniformly in Franka's joint range, seeded).
SAMPLES = 400
SEED = 0


def panda_link_radii(hand: bool) -> np.ndarray:
    """The ``panda`` radii (m) of the 7 segments, with or without the hand."""
    return np.array(PANDA_LINK_RADII["hand" if hand else "flange"])


def _obj_vertices(path: Path) -> np.ndarray:
    """The vertices of a Wavefront OBJ file, (V, 3), in its units (the Panda's: m)."""
    with path.open() as file:
        return np.array([[float(x) for x in line.split()[1:4]] for line in file if line.startswith("v ")])


def covered_links(hand: bool) -> dict[str, tuple[str, np.ndarray]]:
    """The meshes to cover: link frame name → (mesh file, 4×4 placement of the mesh in that frame)."""
    links = {f"panda_link{k}": (f"link{k}.obj", np.eye(4)) for k in range(1, 8)}
    if hand:
        turned = np.diag([-1.0, -1.0, 1.0, 1.0])  # the right finger's mesh, turned by π about z
        links["panda_hand"] = ("hand.obj", np.eye(4))
        links["panda_leftfinger"] = ("finger.obj", np.eye(4))
        links["panda_rightfinger"] = ("finger.obj", turned)
    return links


def link_segment_distances(hand: bool, samples: int = SAMPLES, seed: int = SEED) -> dict[str, np.ndarray]:
    """For every covered link, the largest distance (m) of its mesh's vertices to each of the 7
    segments over ``samples`` seeded configurations: link name → (7,)."""

    robot = RobotModel(PandaDescription(hand=hand))
    model, data = robot.model, robot.model.createData()
    kinematics = robot.create_data()
    meshes = {
        name: (_obj_vertices(Path(_mesh_dir()) / file), placement)
        for name, (file, placement) in covered_links(hand).items()
    }
    limits = PandaLimits()
    configurations = np.random.default_rng(seed).uniform(limits.q_min, limits.q_max, size=(samples, 7))
    found = {name: np.zeros(7) for name in meshes}
    for q in configurations:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        points = kinematics.joint_points(q)
        starts, direction = points[:-1], points[1:] - points[:-1]
        length_sq = (direction * direction).sum(axis=1)
        for name, (vertices, placement) in meshes.items():
            pose = np.asarray(data.oMf[model.getFrameId(name)].homogeneous) @ placement
            world = vertices @ pose[:3, :3].T + pose[:3, 3]
            relative = world[:, None, :] - starts[None]
            lam = np.clip((relative * direction).sum(axis=2) / np.where(length_sq > 0, length_sq, 1.0), 0.0, 1.0)
            lam = np.where(length_sq > 0, lam, 0.0)
            distance = np.linalg.norm(relative - lam[..., None] * direction[None], axis=2).max(axis=0)
            found[name] = np.maximum(found[name], distance)
    return found


def covering_radii(hand: bool, samples: int = SAMPLES, seed: int = SEED) -> tuple[tuple[float, ...], dict[str, int]]:
    """The 7 radii (m) and which segment (0-based) covers each link."""
    distances = link_segment_distances(hand, samples, seed)
    assignment = {name: int(np.argmin(row)) for name, row in distances.items()}
    radii = [0.0] * 7
    for name, segment in assignment.items():
        needed = math.ceil((distances[name][segment] + MARGIN) * 1000.0 - 1e-9) / 1000.0
        radii[segment] = max(radii[segment], needed)
    return tuple(radii), assignment


def main() -> int:
    for label, hand in (("flange", False), ("hand", True)):
        distances = link_segment_distances(hand)
        radii, assignment = covering_radii(hand)
        print(f"{label}: largest vertex distance (m) of each link to segments p1→p2 … p7→p8")
        for name, row in distances.items():
            marks = " ".join(f"{value:6.3f}{'*' if assignment[name] == i else ' '}" for i, value in enumerate(row))
            print(f"  {name:18} {marks}")
        print(f'    "{label}": {radii},')
    return 0


if __name__ == "__main__":
    sys.exit(main())
