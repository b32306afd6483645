"""Franka's reflexes: onsets reported once, the largest violation kept per kind."""

import numpy as np
import pytest

from ergsim.sim.reflexes import ReflexMonitor
from ergsim.sim.status import REFLEX_KINDS
from tests.conftest import Q0

REST = np.zeros(7)
NO_TWIST = np.zeros(6)


def test_nothing_reported_within_limits(limits):
    monitor = ReflexMonitor(limits)
    assert monitor.check(0.0, Q0, REST, np.ones(7), NO_TWIST) == []
    assert monitor.max_violation == dict.fromkeys(REFLEX_KINDS, 0.0)


def test_onset_reported_once_then_again_after_recovery(limits):
    monitor = ReflexMonitor(limits)
    fast = np.zeros(7)
    fast[2] = -2.5
    assert [r.kind for r in monitor.check(0.0, Q0, fast, REST, NO_TWIST)] == ["joint_velocity"]
    fast[2] = -2.6
    assert monitor.check(0.001, Q0, fast, REST, NO_TWIST) == []
    assert monitor.check(0.002, Q0, REST, REST, NO_TWIST) == []
    again = monitor.check(0.003, Q0, fast, REST, NO_TWIST)
    assert len(again) == 1 and again[0].t == 0.003 and again[0].joint == 3
    assert monitor.max_violation["joint_velocity"] == pytest.approx(2.6 - 2.175)
    assert len(monitor.reflexes) == 2


def test_end_effector_speed_norms(limits):
    monitor = ReflexMonitor(limits)
    twist = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 3.0])  # 1.732 m/s, 3 rad/s
    started = monitor.check(0.0, Q0, REST, REST, twist)
    assert {r.kind for r in started} == {"ee_linear_velocity", "ee_angular_velocity"}
    assert monitor.max_violation["ee_linear_velocity"] == pytest.approx(np.sqrt(3) - 1.7)
    assert monitor.max_violation["ee_angular_velocity"] == pytest.approx(0.5)
    assert "beyond 1.7 m/s" in str(next(r for r in started if r.kind == "ee_linear_velocity"))


def test_joint_range_both_sides(limits):
    monitor = ReflexMonitor(limits)
    q = Q0.copy()
    q[5] = limits.q_min[5] - 0.2
    (reflex,) = monitor.check(0.0, q, REST, REST, NO_TWIST)
    assert reflex.kind == "joint_position" and reflex.joint == 6 and reflex.limit == limits.q_min[5]
    assert monitor.max_violation["joint_position"] == pytest.approx(0.2)
    assert reflex.as_dict()["kind"] == "joint_position"


def test_the_fast_test_decides_as_the_full_check(limits):
    """Ticks on, just inside and just beyond every limit (and NaN): the monitor with its fast
    test reports the same onsets and keeps the same largest violations as the full check alone."""
    rng = np.random.default_rng(4)
    fast, full = ReflexMonitor(limits), ReflexMonitor(limits)
    full.check = full._check  # the full check of every kind, every tick
    edges = {
        "tau": limits.tau_max,
        "q_low": limits.q_min,
        "q_high": limits.q_max,
        "dq": limits.dq_max,
    }
    for k in range(4000):
        q = rng.uniform(limits.q_min, limits.q_max)
        dq = rng.uniform(-0.5, 0.5, 7) * limits.dq_max
        tau = rng.uniform(-0.5, 0.5, 7) * limits.tau_max
        twist = rng.uniform(-0.3, 0.3, 6)
        joint = rng.integers(7)
        which = rng.integers(8)
        nudge = rng.choice([-1e-12, 0.0, 1e-12, 1e-3])
        if which == 0:
            tau[joint] = edges["tau"][joint] * (1 + nudge) * rng.choice([-1, 1])
        elif which == 1:
            q[joint] = edges["q_low"][joint] - nudge
        elif which == 2:
            q[joint] = edges["q_high"][joint] + nudge
        elif which == 3:
            dq[joint] = edges["dq"][joint] * (1 + nudge) * rng.choice([-1, 1])
        elif which == 4:
            direction = rng.normal(size=3)
            twist[:3] = direction / np.linalg.norm(direction) * limits.ee_linear_speed_max * (1 + nudge)
        elif which == 5:
            direction = rng.normal(size=3)
            twist[3:] = direction / np.linalg.norm(direction) * limits.ee_angular_speed_max * (1 + nudge)
        elif which == 6 and k % 50 == 0:
            dq[joint] = np.nan
        t = k * 0.001
        assert fast.check(t, q, dq, tau, twist) == full.check(t, q, dq, tau, twist), k
    assert fast.reflexes == full.reflexes and len(fast.reflexes) > 100
    assert fast.max_violation == full.max_violation
