"""The simulated world: the PyBullet plant, Franka's reflexes and the multi-rate loop."""

from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reflexes import Reflex, ReflexMonitor

__all__ = ["PyBulletPlant", "Reflex", "ReflexMonitor"]
