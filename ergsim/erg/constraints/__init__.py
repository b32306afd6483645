"""The constraints of the paper, one class each (see :class:`Constraint`).

The obstacle constraints (walls, spheres, cylinders, boxes) are the kinds of
:mod:`ergsim.obstacles`, each in its own module with everything else about that kind.
"""

from ergsim.erg.constraints.base import Constraint, InfluenceConstraint, ObstacleConstraint, SegmentObstacleConstraint
from ergsim.erg.constraints.ee_velocity import EEVelocityConstraint
from ergsim.erg.constraints.joint_position import JointPositionConstraint
from ergsim.erg.constraints.joint_velocity import JointVelocityConstraint
from ergsim.erg.constraints.terminal_clearance import TerminalClearanceConstraint
from ergsim.erg.constraints.terminal_energy import TerminalEnergyConstraint
from ergsim.erg.constraints.terminal_limits import (
    TerminalJointRangeConstraint,
    TerminalSpeedConstraint,
    TerminalTorqueConstraint,
)
from ergsim.erg.constraints.torque import TorqueConstraint

__all__ = [
    "Constraint",
    "EEVelocityConstraint",
    "InfluenceConstraint",
    "JointPositionConstraint",
    "JointVelocityConstraint",
    "ObstacleConstraint",
    "SegmentObstacleConstraint",
    "TerminalClearanceConstraint",
    "TerminalEnergyConstraint",
    "TerminalJointRangeConstraint",
    "TerminalSpeedConstraint",
    "TerminalTorqueConstraint",
    "TorqueConstraint",
]
