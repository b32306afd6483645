"""The shipped Panda description: Gaz et al.'s inertials, pybullet_data meshes, payload, hand."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ergsim.errors import ParameterError
from ergsim.robot import PandaDescription, Payload

# Gaz et al., IEEE RA-L 2019, identified link masses (kg) and centres of mass (m, link frames).
GAZ_MASSES = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]
GAZ_COMS = [
    [3.875e-03, 2.081e-03, -4.762e-02],
    [-3.141e-03, -2.872e-02, 3.495e-03],
    [2.7518e-02, 3.9252e-02, -6.6502e-02],
    [-5.317e-02, 1.04419e-01, 2.7454e-02],
    [-1.1953e-02, 4.1065e-02, -3.8437e-02],
    [6.0149e-02, -1.4117e-02, -1.0517e-02],
    [1.0517e-02, -4.252e-03, 6.1597e-02],
]


def links(urdf: str) -> dict[str, ET.Element]:
    return {link.get("name"): link for link in ET.fromstring(urdf).iter("link")}


def test_links_carry_gaz_inertial_parameters():
    parsed = links(PandaDescription().urdf)
    for i, (mass, com) in enumerate(zip(GAZ_MASSES, GAZ_COMS, strict=True), start=1):
        inertial = parsed[f"panda_link{i}"].find("inertial")
        assert float(inertial.find("mass").get("value")) == pytest.approx(mass, rel=1e-12)
        xyz = [float(v) for v in inertial.find("origin").get("xyz").split()]
        np.testing.assert_allclose(xyz, com, rtol=1e-12)


def test_every_link_states_its_inertia():
    # PyBullet gives 1 kg to a link without <inertial>; Pinocchio gives 0. Both must read the same.
    for name, link in links(PandaDescription(hand=True, payload=Payload(1.0)).urdf).items():
        assert link.find("inertial") is not None, name


def test_collision_meshes_come_from_installed_pybullet_data():
    import pybullet_data

    urdf = PandaDescription().urdf
    meshes = [mesh.get("filename") for mesh in ET.fromstring(urdf).iter("mesh")]
    assert len(meshes) >= 10
    for filename in meshes:
        assert Path(filename).is_file(), filename
        assert Path(filename).is_relative_to(pybullet_data.getDataPath())
    repo = Path(__file__).resolve().parents[2]
    assert not list(repo.joinpath("ergsim").rglob("*.obj")), "meshes must not be copied into the repository"


def test_seven_revolute_joints_and_fixed_fingers():
    joints = list(ET.fromstring(PandaDescription(hand=True).urdf).iter("joint"))
    kinds = {j.get("name"): j.get("type") for j in joints}
    assert sum(kind == "revolute" for kind in kinds.values()) == 7
    assert kinds["panda_finger_joint1"] == "fixed"
    assert kinds["panda_finger_joint2"] == "fixed"
    assert "prismatic" not in kinds.values()


def test_hand_is_optional():
    assert "panda_hand" in links(PandaDescription(hand=True).urdf)
    assert "panda_hand" not in links(PandaDescription(hand=False).urdf)
    assert PandaDescription(hand=True).ee_frame == "panda_hand_tcp"
    assert PandaDescription(hand=False).ee_frame == "panda_link8"


def test_payload_adds_its_mass_at_the_flange():
    bare = pin.buildModelFromXML(PandaDescription(hand=False).urdf)
    loaded = pin.buildModelFromXML(PandaDescription(hand=False, payload=Payload(2.5, [0, 0, 0.05])).urdf)
    assert pin.computeTotalMass(loaded) - pin.computeTotalMass(bare) == pytest.approx(2.5)
    # The payload is lumped into joint 7's body with its centre of mass 5 cm along the flange z axis.
    flange = bare.frames[bare.getFrameId("panda_link8")].placement.translation
    inertia_7 = loaded.inertias[7]
    bare_7 = bare.inertias[7]
    lumped_com = (inertia_7.mass * inertia_7.lever - bare_7.mass * bare_7.lever) / 2.5
    np.testing.assert_allclose(lumped_com, flange + [0, 0, 0.05], atol=1e-12)


def test_payload_inertia_forms():
    assert Payload(1.0).inertia is None
    np.testing.assert_allclose(Payload(1.0, inertia=[1, 2, 2]).inertia_tensor(), np.diag([1, 2, 2]))
    tensor = Payload(1.0, inertia=[0.02, 0.02, 0.02, 0.001, 0.0, 0.0]).inertia_tensor()
    assert tensor[0, 1] == tensor[1, 0] == 0.001


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass": -1.0}, r"^payload.mass: must be >= 0"),
        ({"mass": 1.0, "com": [0, 0]}, r"^payload.com: expected 3 values"),
        ({"mass": 1.0, "com": [0, 0, float("nan")]}, r"^payload.com: values must be finite"),
        ({"mass": 1.0, "inertia": [1, 1]}, r"^payload.inertia: expected 3 or 6 values"),
        ({"mass": 1.0, "inertia": [-1, 1, 1]}, r"^payload.inertia: must be positive semi-definite"),
        ({"mass": 1.0, "inertia": [1, 1, 5]}, r"^payload.inertia: violates the triangle inequality"),
    ],
)
def test_bad_payloads(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Payload(**kwargs)


def test_urdf_file_is_cached_by_content():
    a = PandaDescription(hand=False, payload=Payload(2.5, [0, 0, 0.05])).urdf_path()
    b = PandaDescription(hand=False, payload=Payload(2.5, [0, 0, 0.05])).urdf_path()
    c = PandaDescription(hand=False, payload=Payload(2.0, [0, 0, 0.05])).urdf_path()
    assert a == b != c
    assert a.read_text() == PandaDescription(hand=False, payload=Payload(2.5, [0, 0, 0.05])).urdf
