"""ERG tick time on the paper's Exp. 1 (obstacle-free, five constraints), like Fig. 14.

Runs the closed loop (safeguarded ERG at 100 Hz, PD+g and PyBullet at 1 kHz) and prints, per
part of the tick, the mean, standard deviation, median and 99th percentile in ms. Also times
one 100-step prediction in isolation. Numbers, not asserts: compare runs on one machine.

    .venv/bin/python benchmarks/erg_tick.py [--update literal|safeguarded] [--duration 9.5]
"""

from __future__ import annotations

import argparse
import platform
import time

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
from ergsim.sim import PyBulletPlant
from ergsim.sim.loop import ClosedLoop
from ergsim.sim.reference import StepReference

KP = [120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0]
KD = [8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0]
Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
STEPS = [
    (0.5, [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]),
    (3.5, [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]),
    (6.5, Q0),
]
PARTS = ("nf", "prediction", "margins", "dsm", "safeguard", "total")


class Timings:
    def __init__(self) -> None:
        self.ms = {part: [] for part in PARTS}

    def on_control(self, tick) -> None:
        pass

    def on_erg(self, t, step) -> None:
        for part in PARTS:
            self.ms[part].append(step.compute_ms[part])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", default="safeguarded", choices=("safeguarded", "literal"))
    parser.add_argument("--duration", type=float, default=9.5, help="simulated time, s")
    args = parser.parse_args()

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
    governor = Governor(robot, KP, KD, constraints, eta=0.05, rate=100.0, update=args.update)
    governor.reset(Q0)

    repeats = 300
    rng = np.random.default_rng(0)
    states = [(Q0 + rng.normal(0, 0.1, 7), rng.normal(0, 0.5, 7)) for _ in range(repeats)]
    start = time.perf_counter()
    for q, dq in states:
        governor.predictor.predict(q, dq, Q0)
    single = (time.perf_counter() - start) / repeats * 1e3

    timings = Timings()
    with PyBulletPlant(description, limits, q0=Q0) as plant:
        loop = ClosedLoop(plant, PDGravity(robot, KP, KD), StepReference(Q0, STEPS), governor)
        start = time.perf_counter()
        loop.run(args.duration, (timings,))
        wall = time.perf_counter() - start

    machine = platform.processor() or platform.machine()
    print(f"ergsim ERG tick benchmark: Exp 1, {args.update} update at 100 Hz, {machine}")
    print(f"one prediction ({governor.predictor.steps} steps of {governor.predictor.dt * 1e3:g} ms): {single:.3f} ms")
    print(
        f"closed loop: {args.duration:g} s simulated in {wall:.2f} s wall (real-time factor {args.duration / wall:.2f})"
    )
    print(
        f"{'part':<11}{'mean':>8}{'std':>8}{'p50':>8}{'p99':>8}   (ms per ERG tick, {len(timings.ms['total'])} ticks)"
    )
    for part in PARTS:
        values = np.array(timings.ms[part])
        print(
            f"{part:<11}{values.mean():8.3f}{values.std():8.3f}"
            f"{np.percentile(values, 50):8.3f}{np.percentile(values, 99):8.3f}"
        )


if __name__ == "__main__":
    main()
