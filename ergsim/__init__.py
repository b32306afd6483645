"""ergsim: a scenario simulator for the trajectory-based Explicit Reference Governor.

Merckaert et al., "Real-Time Motion Control of Robotic Manipulators for Safe Human-Robot
Coexistence". SI units throughout, angles in radians.
"""

__version__ = "0.1.0"

#: The Python API (:mod:`ergsim.api`): ``ergsim.load``, ``ergsim.run``, ``ergsim.read_log`` and
#: ``ergsim.simulate``.
API = ("load", "run", "read_log", "simulate")


def __getattr__(name: str):
    # Resolved on first use, not at import: ``import ergsim.robot`` (or the CLI's start-up) must
    # not import the simulator, PyBullet and the log writer that the API's functions need.
    if name in API:
        from ergsim import api

        return getattr(api, name)
    raise AttributeError(f"module 'ergsim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *API])
