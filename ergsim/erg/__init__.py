"""The trajectory-based Explicit Reference Governor (paper Sec. IV-B)."""

from ergsim.erg.governor import Governor, GovernorStep
from ergsim.erg.navigation import NavigationField, attraction
from ergsim.erg.prediction import Prediction, Predictor

__all__ = ["Governor", "GovernorStep", "NavigationField", "Prediction", "Predictor", "attraction"]
