"""Print the first ERG ticks of the paper's Exp. 1 (the obstacle-free step to qA).

A short look at the governor at work: Δ and its terms, the fraction of the step the
safeguard accepted, and how far q_v and q are from q_r. SI units, angles in rad.
"""

from __future__ import annotations

import numpy as np

from ergsim.control import PDGravity
from ergsim.erg import Governor
from ergsim.erg.constraints import (
    EEVelocityConstraint,
    JointPositionConstraint,
    JointVelocityConstraint,
    TerminalEnergyConstraint,
    TorqueConstraint,
)
from ergsim.robot import PandaDescription, PandaLimits, Payload, RobotModel
from ergsim.sim.loop import ClosedLoop
from ergsim.sim.plant import PyBulletPlant
from ergsim.sim.reference import StepReference

KP = [120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0]
KD = [8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0]
Q0 = [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
QA = [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]


class PrintTicks:
    def __init__(self, reference: StepReference) -> None:
        self.reference = reference
        self.q = np.array(Q0)

    def on_control(self, tick) -> None:
        self.q = tick.q

    def on_erg(self, t: float, step) -> None:
        q_r = self.reference(t)
        terms = " ".join(f"{name}={value:7.2f}" for name, value in step.terms.items())
        print(
            f"t={t:5.2f} s  Δ={step.delta:7.2f}  step={step.step_fraction:5.3f}  "
            f"|q_r-q_v|={np.linalg.norm(q_r - step.q_v):.3f} rad  |q_r-q|={np.linalg.norm(q_r - self.q):.3f} rad  "
            f"{step.compute_ms['total']:5.2f} ms  [{terms}]"
        )


def main() -> None:
    description = PandaDescription(hand=False, payload=Payload(2.5, [0.0, 0.0, 0.05]))
    limits = PandaLimits()
    robot = RobotModel(description)
    constraints = [
        TorqueConstraint(limits.tau_max, kappa=9.0),
        JointPositionConstraint(limits.q_min, limits.q_max, kappa=115.0, delta=0.1, zeta=0.15),
        JointVelocityConstraint(limits.dq_max, kappa=70.0),
        EEVelocityConstraint(limits.ee_linear_speed_max, limits.ee_angular_speed_max, kappa=70.0),
        TerminalEnergyConstraint(e_term=12.0, kappa=7.5),
    ]
    governor = Governor(robot, KP, KD, constraints, eta=0.05, rate=100.0)
    reference = StepReference(Q0, [(0.05, QA)])
    with PyBulletPlant(description, limits, dt=1e-3, q0=Q0) as plant:
        loop = ClosedLoop(plant, PDGravity(robot, KP, KD), reference, governor)
        print("Exp 1, first 0.3 s of the step to qA (safeguarded ERG at 100 Hz, PD+g and plant at 1 kHz)")
        loop.run(0.3, observers=(PrintTicks(reference),))
        violated = {kind: value for kind, value in plant.monitor.max_violation.items() if value > 0}
        print("limits exceeded:", violated or "none")


if __name__ == "__main__":
    main()
