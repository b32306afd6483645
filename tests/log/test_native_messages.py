"""ergsim._native.ErgStateEncoder and ClearanceEncoder, the compiled encoders of /erg/state and
/constraints/clearance, against protobuf's own deterministic serialisation on random inputs (the
same bytes); what they refuse (RunLog then takes protobuf's path, which names it); and a run's
log written with them and without them holds the same messages, the compiled one protobuf's
deterministic bytes for every ERG-rate message."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mcap.reader import make_reader

from ergsim.erg.native import native_module
from ergsim.log import messages, read_log, writer
from ergsim.logged_run import run_scenario
from ergsim.scenario import load_scenario
from tests.paths import SCENARIOS

native = native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the compiled kernel is not built")

TERMS = ["torque", "joint_range", "obstacle:wall", "obstacle:person:hand", "terminal_energy", "z"]
PARTS = ["nf", "prediction", "margins", "dsm", "safeguard", "total"]
OBSTACLES = ["wall", "person:hand", "person:forearm_left"]
PERCEIVED = ["person:hand", "person:forearm_left"]
LIMITS = ["joint_position", "joint_velocity", "torque"]
ODD = (None, math.nan, -math.inf, 0.0, -0.0)


def _value(rng: np.random.Generator) -> float | None:
    return ODD[int(rng.integers(len(ODD)))] if rng.random() < 0.3 else float(rng.normal(scale=10.0))


def _erg_reference(t, q_r, q_v, delta, terms, rho_att, rho_rep, parts, step_fraction, predictions) -> bytes:
    message = messages.ErgState(
        t=t, q_r=q_r.tolist(), q_v=q_v.tolist(), rho_att=rho_att.tolist(), rho_rep=rho_rep.tolist()
    )
    message.predictions = predictions
    for field, value in (("delta", delta), ("step_fraction", step_fraction)):
        if value is not None and math.isfinite(value):
            setattr(message, field, value)
    message.delta_terms.update({k: v for k, v in terms.items() if v is not None and math.isfinite(v)})
    message.compute_ms.update({k: v for k, v in parts.items() if v is not None and math.isfinite(v)})
    return message.SerializeToString(deterministic=True)


def test_erg_state_bytes_are_protobuf_s() -> None:
    rng = np.random.default_rng(1)
    encoder = native.ErgStateEncoder(TERMS, PARTS)
    for trial in range(300):
        n = int(rng.integers(1, 9))
        vectors = [rng.normal(size=n) for _ in range(4)]
        if trial % 6 == 0:
            vectors[1][:] = 0.0
        vectors[2] = np.repeat(vectors[2], 2)[::2]  # a strided view
        t = 0.0 if trial % 5 == 0 else float(rng.uniform(0.0, 1e4))
        terms = {name: _value(rng) for name in rng.permutation(TERMS) if rng.random() < 0.8}
        parts = {name: _value(rng) for name in PARTS if rng.random() < 0.8}
        delta, step_fraction = _value(rng), _value(rng)
        predictions = int((0, 1, 127, 128, 300, 2**32 - 1)[trial % 6])
        args = (t, vectors[0], vectors[1], delta, terms, vectors[2], vectors[3], parts, step_fraction, predictions)
        assert encoder.encode(*args) == _erg_reference(*args), trial


def test_clearance_bytes_are_protobuf_s() -> None:
    rng = np.random.default_rng(2)
    encoder = native.ClearanceEncoder(OBSTACLES, PERCEIVED, LIMITS)
    keys = ("clearance", "mesh_clearance", "delta")
    for trial in range(300):
        obstacles = {}
        for name in rng.permutation(OBSTACLES):
            if rng.random() < 0.8:
                more = ("perceived_clearance",) if name in PERCEIVED else ()
                obstacles[str(name)] = {key: _value(rng) for key in keys + more if rng.random() < 0.8}
        limits = {name: _value(rng) for name in LIMITS if rng.random() < 0.8}
        t = 0.0 if trial % 7 == 0 else float(rng.uniform(0.0, 1e4))
        reference = messages.Clearance(t=t)
        for name, values in obstacles.items():
            entry = reference.obstacles[name]  # an obstacle without a value is an empty entry
            for key, value in values.items():
                if value is not None and math.isfinite(value):
                    setattr(entry, key, value)
        reference.limits.update({k: v for k, v in limits.items() if v is not None and math.isfinite(v)})
        assert encoder.encode(t, obstacles, limits) == reference.SerializeToString(deterministic=True), trial


def test_what_they_refuse_and_the_next_message_is_right() -> None:
    erg = native.ErgStateEncoder(TERMS, PARTS)
    q = np.arange(7.0)
    good = (0.5, q, q, 0.1, {"torque": 1.0}, q, q, {"nf": 0.2}, 1.0, 3)
    for position, bad, kind in [
        (4, {"not declared": 1.0}, ValueError),
        (4, {1: 1.0}, ValueError),
        (4, {"torque": "1.5"}, TypeError),  # protobuf's path converts it
        (7, {"nf": [0.1]}, TypeError),
        (1, q.tolist(), TypeError),
        (2, np.arange(7), TypeError),
        (5, np.where(q == 3, np.nan, q), ValueError),
        (3, "0.1", TypeError),
        (9, -1, ValueError),
        (9, 2**32, ValueError),
        (4, (("torque", 1.0),), TypeError),
    ]:
        args = list(good)
        args[position] = bad
        with pytest.raises(kind):
            erg.encode(*args)
    assert erg.encode(*good) == _erg_reference(*good)

    clearance = native.ClearanceEncoder(OBSTACLES, PERCEIVED, LIMITS)
    limits = {"torque": 2.0}
    for obstacles, lims, kind in [
        ({"elsewhere": {"clearance": 0.1}}, limits, ValueError),
        ({"wall": {"perceived_clearance": 0.1}}, limits, ValueError),  # not perceived
        ({"wall": {"clearance": 0.1, "distance": 0.2}}, limits, ValueError),
        ({"wall": [("clearance", 0.1)]}, limits, TypeError),
        ({"wall": {"clearance": "0.1"}}, limits, TypeError),
        ({"wall": {"clearance": 0.1}}, {"speed": 1.0}, ValueError),
    ]:
        with pytest.raises(kind):
            clearance.encode(1.0, obstacles, lims)
    expected = messages.Clearance(t=1.0)
    expected.obstacles["wall"].clearance = 0.3
    expected.limits["torque"] = 2.0
    assert clearance.encode(1.0, {"wall": {"clearance": 0.3}}, limits) == expected.SerializeToString(deterministic=True)
    with pytest.raises(ValueError, match="a perceived name that is not an obstacle"):
        native.ClearanceEncoder(OBSTACLES, ["nobody"], LIMITS)
    with pytest.raises(ValueError, match="a name given twice"):
        native.ErgStateEncoder(["a", "a"], PARTS)


def _raw_messages(path) -> dict[str, list[bytes]]:
    raw: dict[str, list[bytes]] = {}
    with path.open("rb") as file:
        for _, channel, message in make_reader(file).iter_messages(log_time_order=False):
            raw.setdefault(channel.topic, []).append(message.data)
    return raw


def test_a_run_s_log_holds_the_same_messages_with_and_without_them(tmp_path, monkeypatch) -> None:
    scenario = load_scenario(SCENARIOS / "exp6_human_follow_reference_capsules.yaml", ["duration=0.3"])
    compiled = run_scenario(scenario, tmp_path / "compiled")
    with monkeypatch.context() as patch:
        patch.setattr(writer, "compiled_module", lambda: None)
        python = run_scenario(scenario, tmp_path / "python")
    assert compiled.status == python.status == "completed"
    got, expected = read_log(compiled.log).messages, read_log(python.log).messages
    for topic in ("/erg/state",):  # the tick's wall times aside
        for message in (*got[topic], *expected[topic]):
            assert message.pop("compute_ms")
    for topic in ("/robot/joint_state", "/erg/state", "/constraints/clearance", "/events"):
        assert got[topic] == expected[topic], topic
    assert len(got["/erg/state"]) == 30 and len(got["/constraints/clearance"]) == 30
    raw = _raw_messages(compiled.log)
    for topic, kind in (("/erg/state", messages.ErgState), ("/constraints/clearance", messages.Clearance)):
        # protobuf's map order is its own; the compiled encoders' the names' order
        assert all(data == kind.FromString(data).SerializeToString(deterministic=True) for data in raw[topic]), topic
    assert len(messages.ErgState.FromString(raw["/erg/state"][0]).delta_terms) > 1
    assert len(messages.Clearance.FromString(raw["/constraints/clearance"][0]).obstacles) > 1
