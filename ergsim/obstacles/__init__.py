"""The obstacle kinds: each one module, found here by discovery.

Every module of this package that defines ``KIND`` (an :class:`~ergsim.obstacles.kind.ObstacleKind`)
is a kind: walls, spheres, cylinders, boxes. Adding a kind is adding a module; the scenario
schema, the run's metrics and the campaign ask the registry (:data:`KINDS`), the environment's
people get it passed down (:mod:`ergsim.build`), and the mesh-clearance world and /scene ask
each obstacle (its constraint class's ``mesh`` and ``draw``). People's body parts are spheres
(the head) and cylinders (the arms).
"""

from __future__ import annotations

import importlib
import pkgutil

from ergsim.erg.constraints import ObstacleConstraint
from ergsim.obstacles.kind import MeshShape, ObstacleKind, Placement, Primitives

#: The order kinds are listed in (the scenario's obstacles section, summaries); others follow by name.
_ORDER = ("wall", "sphere", "cylinder")


def _discover() -> dict[str, ObstacleKind]:
    found: dict[str, ObstacleKind] = {}
    for module in pkgutil.iter_modules(__path__):
        kind = getattr(importlib.import_module(f"{__name__}.{module.name}"), "KIND", None)
        if isinstance(kind, ObstacleKind):
            if kind.name in found:
                raise RuntimeError(f"two obstacle kinds are named {kind.name!r}")
            found[kind.name] = kind
    ranked = sorted(found, key=lambda name: (_ORDER.index(name) if name in _ORDER else len(_ORDER), name))
    return {name: found[name] for name in ranked}


#: Every kind, by name, in listing order.
KINDS: dict[str, ObstacleKind] = _discover()


def kind_of(obstacle: ObstacleConstraint) -> ObstacleKind:
    """The kind of an obstacle constraint (by its class)."""
    for kind in KINDS.values():
        if isinstance(obstacle, kind.constraint):
            return kind
    raise TypeError(f"{obstacle!r} is not an obstacle of a known kind ({', '.join(KINDS)})")


def group(name: str) -> ObstacleKind:
    """The kind whose scenario key is ``obstacles.<name>``."""
    for kind in KINDS.values():
        if kind.group == name:
            return kind
    raise KeyError(name)


__all__ = ["KINDS", "MeshShape", "ObstacleKind", "Placement", "Primitives", "group", "kind_of"]
