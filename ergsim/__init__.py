"""ergsim: a scenario simulator for the trajectory-based Explicit Reference Governor.

Merckaert et al., "Real-Time Motion Control of Robotic Manipulators for Safe Human-Robot
Coexistence". SI units throughout, angles in radians.
"""

__version__ = "0.1.0"
