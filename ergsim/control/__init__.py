"""The pre-stabilising control layer (paper Sec. IV-A)."""

from ergsim.control.pd_gravity import PDGravity

__all__ = ["PDGravity"]
