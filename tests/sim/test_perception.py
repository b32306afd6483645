"""Perception: latency, seeded noise and dropouts over a real marker trace."""

import numpy as np
import pytest

from ergsim.errors import ParameterError
from ergsim.human import keyframe_trace
from ergsim.sim.perception import Perception

MOVING = keyframe_trace([(0.0, {"m": [0.0, 0.0, 0.0]}), (1.0, {"m": [1.0, 0.0, 0.0]})])


def test_exact_perception_is_the_trace():
    perception = Perception(MOVING, 0.0, 0.0, 0.0, np.random.default_rng(0))
    for t in (0.0, 0.3, 0.5, 1.0):
        np.testing.assert_array_equal(perception.sample(t), MOVING.position(t))


def test_latency_shows_the_past():
    perception = Perception(MOVING, 0.1, 0.0, 0.0, np.random.default_rng(0))
    np.testing.assert_array_equal(perception.sample(0.5), MOVING.position(0.4))
    np.testing.assert_array_equal(perception.sample(0.05), MOVING.position(0.0))


def test_noise_is_gaussian_and_seeded():
    def samples(seed):
        perception = Perception(MOVING, 0.0, 0.002, 0.0, np.random.default_rng(seed))
        return np.array([perception.sample(0.5)[0] for _ in range(4000)]) - MOVING.position(0.5)[0]

    errors = samples(1)
    assert errors.std() == pytest.approx(0.002, rel=0.05)
    assert abs(errors.mean()) < 1e-4
    np.testing.assert_array_equal(errors, samples(1))  # the same seed, the same log
    assert not np.array_equal(errors, samples(2))


def test_dropouts():
    perception = Perception(MOVING, 0.0, 0.0, 0.2, np.random.default_rng(3))
    lost = sum(perception.sample(0.5) is None for _ in range(5000))
    assert lost == perception.dropped
    assert lost / 5000 == pytest.approx(0.2, abs=0.02)


def test_bad_parameters():
    with pytest.raises(ParameterError, match=r"^perception\.dropout: must be < 1"):
        Perception(MOVING, 0.0, 0.0, 1.0, np.random.default_rng(0))
    with pytest.raises(ParameterError, match=r"^perception\.latency: must be >= 0"):
        Perception(MOVING, -0.01, 0.0, 0.0, np.random.default_rng(0))
