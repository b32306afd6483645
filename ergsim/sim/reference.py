"""Joint references q_r(t)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ergsim import checks
from ergsim.errors import ParameterError


class StepReference:
    """A piecewise-constant q_r(t): ``initial`` until the first step, then each step's q from
    its time on (paper Exp. 1: steps at 0.5 s, 3.5 s and 6.5 s).

    Args:
        initial: q_r before the first step, rad.
        steps: (t, q) pairs, t in s (strictly increasing), q in rad.
    """

    def __init__(self, initial: np.ndarray, steps: Sequence[tuple[float, np.ndarray]] = ()) -> None:
        self.initial = checks.vector("reference.initial", initial)
        n = self.initial.shape[0]
        self.times = np.array(
            [checks.nonnegative(f"reference.joint_steps[{i}].t", t) for i, (t, _) in enumerate(steps)]
        )
        self.targets = [checks.vector(f"reference.joint_steps[{i}].q", q, n) for i, (_, q) in enumerate(steps)]
        if np.any(np.diff(self.times) <= 0):
            raise ParameterError("reference.joint_steps", f"times must increase strictly, got {self.times.tolist()}")

    def __call__(self, t: float) -> np.ndarray:
        index = int(np.searchsorted(self.times, t, side="right"))
        return self.initial if index == 0 else self.targets[index - 1]
