"""Hand-built predictions for margin tests."""

import numpy as np

from ergsim.erg.prediction import Prediction


def hand_built_prediction(steps: int = 5, seed: int = 0, **overrides) -> Prediction:
    """A prediction with random but plausible arrays; any field can be overridden."""
    rng = np.random.default_rng(seed)
    fields = {
        "q_v": rng.normal(size=7) * 0.5,
        "dt": 0.002,
        "q": rng.normal(size=(steps + 1, 7)) * 0.5,
        "dq": rng.normal(size=(steps + 1, 7)),
        "tau": rng.normal(size=(steps, 7)) * 10,
        "points": rng.normal(size=(steps + 1, 8, 3)) * 0.3 + [0.3, 0.0, 0.5],
        "ee_twist": rng.normal(size=(steps + 1, 6)) * 0.5,
        "terminal_energy": 3.0,
        "valid": True,
    }
    fields.update(overrides)
    return Prediction(**fields)
