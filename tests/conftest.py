"""Shared fixtures: the paper's Panda (Sec. V) and its Exp. 1 parameters."""

from __future__ import annotations

import numpy as np
import pytest

from ergsim.erg.constraints import (
    EEVelocityConstraint,
    JointPositionConstraint,
    JointVelocityConstraint,
    TerminalEnergyConstraint,
    TorqueConstraint,
)
from ergsim.robot import PandaDescription, PandaLimits, Payload, RobotModel

KP = np.array([120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0])
KD = np.array([8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0])
Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
QA = np.array([0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75])
QB = np.array([0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85])
EXP1_STEPS = [(0.5, QA), (3.5, QB), (6.5, Q0)]
PAPER_PAYLOAD = Payload(2.5, [0.0, 0.0, 0.05])


@pytest.fixture(scope="session")
def limits() -> PandaLimits:
    return PandaLimits()


@pytest.fixture(scope="session")
def paper_description() -> PandaDescription:
    """The paper's robot: hand replaced by a 2.5 kg mass on the flange (Sec. V-A)."""
    return PandaDescription(hand=False, payload=PAPER_PAYLOAD)


@pytest.fixture(scope="session")
def robot(paper_description: PandaDescription) -> RobotModel:
    return RobotModel(paper_description)


def exp1_constraints(limits: PandaLimits) -> list:
    """Exp. 1's constraint set with the paper's κ, δ, ζ (Sec. V-C)."""
    return [
        TorqueConstraint(limits.tau_max, kappa=9.0),
        JointPositionConstraint(limits.q_min, limits.q_max, kappa=115.0, delta=0.1, zeta=0.15),
        JointVelocityConstraint(limits.dq_max, kappa=70.0),
        EEVelocityConstraint(limits.ee_linear_speed_max, limits.ee_angular_speed_max, kappa=70.0),
        TerminalEnergyConstraint(e_term=12.0, kappa=7.5),
    ]


def random_configurations(limits: PandaLimits, count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(limits.q_min, limits.q_max, size=(count, 7))


#: Test modules whose tests must share one worker under pytest-xdist (``make test`` runs the
#: suite with ``-n 2 --dist loadgroup``): a local Ray instance at a time.
ONE_WORKER_MODULES = ("tests.sweep.test_ray",)


def pytest_collection_modifyitems(config, items) -> None:
    """Under pytest-xdist, the tests of a module that use a module-scoped fixture (one run, one
    built reader, shared) run on one worker, so the fixture is made once; so do the modules of
    :data:`ONE_WORKER_MODULES`. Every other test goes to whichever worker is free."""
    for item in items:
        module = getattr(item, "module", None)
        if module is None:
            continue
        definitions = getattr(item, "_fixtureinfo", None)
        shared = definitions is not None and any(
            fixture.scope == "module" for fixtures in definitions.name2fixturedefs.values() for fixture in fixtures
        )
        if shared or module.__name__ in ONE_WORKER_MODULES:
            item.add_marker(pytest.mark.xdist_group(module.__name__))
