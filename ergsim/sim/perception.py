"""Perception: how moving obstacles and hand-held plates reach the ERG.

The ERG never sees a marker trace directly. At the perception rate (the paper's Vicon: 100 Hz)
a :class:`Perception` samples the markers as they were ``latency`` seconds ago, adds seeded
Gaussian noise (σ = ``noise_std`` per coordinate) and, with probability ``dropout``, loses the
whole sample (the consumer keeps what it had). Randomness comes only from the scenario's seed,
so the same scenario gives the same log.
"""

from __future__ import annotations

import numpy as np

from ergsim import checks
from ergsim.errors import ParameterError


class Perception:
    """One perception channel (a person, or a plate) over a marker trace.

    Args:
        trace: a :class:`ergsim.human.MarkerTrace` in the robot base frame (ground truth).
        latency: s, ≥ 0.
        noise_std: m, ≥ 0.
        dropout: probability in [0, 1) that a sample is lost.
        rng: the random generator (seeded from the scenario).
    """

    def __init__(self, trace, latency: float, noise_std: float, dropout: float, rng: np.random.Generator) -> None:
        self.trace = trace
        self.latency = checks.nonnegative("perception.latency", latency)
        self.noise_std = checks.nonnegative("perception.noise_std", noise_std)
        self.dropout = checks.nonnegative("perception.dropout", dropout)
        if self.dropout >= 1.0:
            raise ParameterError("perception.dropout", f"must be < 1, got {self.dropout}")
        self.rng = rng
        self.dropped = 0

    def sample(self, t: float) -> np.ndarray | None:
        """The markers as perceived at time ``t`` (s): (M, 3) m with NaN for occluded ones, or
        ``None`` if this sample was dropped."""
        # Draw both random numbers every sample, so dropouts do not shift the noise sequence.
        lost = self.rng.random() < self.dropout
        noise = self.rng.standard_normal((len(self.trace.markers), 3)) * self.noise_std
        if lost:
            self.dropped += 1
            return None
        return self.trace.position(max(t - self.latency, 0.0)) + noise
