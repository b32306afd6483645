"""The simulated world: the PyBullet plant (:mod:`ergsim.sim.plant`), Franka's reflexes
(:mod:`ergsim.sim.reflexes`), the multi-rate loop (:mod:`ergsim.sim.loop`), people and perception
(:mod:`ergsim.sim.environment`), the mesh-clearance world and how the plant differs from the model.

The package itself imports nothing, so that what needs only the runtime vocabulary
(:mod:`ergsim.sim.status`) or an obstacle's mesh record (:mod:`ergsim.sim.shapes`) loads neither
PyBullet nor Pinocchio: import the modules themselves (``from ergsim.sim.plant import PyBulletPlant``).
"""
