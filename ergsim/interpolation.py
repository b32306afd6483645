"""The one time-scaling profile ergsim interpolates keyframes with."""

from __future__ import annotations

from typing import overload

import numpy as np


@overload
def minimum_jerk(s: float) -> float: ...
@overload
def minimum_jerk(s: np.ndarray) -> np.ndarray: ...
def minimum_jerk(s: float | np.ndarray) -> float | np.ndarray:
    """s ↦ 10s³ − 15s⁴ + 6s⁵ on [0, 1] (scalars or arrays): 0 at 0, 1 at 1, with zero first and
    second derivatives at both ends — the minimum-jerk profile of a point-to-point human reach
    (Flash and Hogan, J. Neurosci. 1985), used for marker and pose keyframes."""
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
