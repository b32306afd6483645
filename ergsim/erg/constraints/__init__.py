"""The constraints of the paper, one class each (see :class:`Constraint`)."""

from ergsim.erg.constraints.base import Constraint, InfluenceConstraint, ObstacleConstraint, SegmentObstacleConstraint
from ergsim.erg.constraints.cylinder import CylinderConstraint
from ergsim.erg.constraints.ee_velocity import EEVelocityConstraint
from ergsim.erg.constraints.joint_position import JointPositionConstraint
from ergsim.erg.constraints.joint_velocity import JointVelocityConstraint
from ergsim.erg.constraints.sphere import SphereConstraint
from ergsim.erg.constraints.terminal_clearance import TerminalClearanceConstraint
from ergsim.erg.constraints.terminal_energy import TerminalEnergyConstraint
from ergsim.erg.constraints.torque import TorqueConstraint
from ergsim.erg.constraints.wall import WallConstraint

__all__ = [
    "Constraint",
    "CylinderConstraint",
    "EEVelocityConstraint",
    "InfluenceConstraint",
    "JointPositionConstraint",
    "JointVelocityConstraint",
    "ObstacleConstraint",
    "SegmentObstacleConstraint",
    "SphereConstraint",
    "TerminalClearanceConstraint",
    "TerminalEnergyConstraint",
    "TorqueConstraint",
    "WallConstraint",
]
