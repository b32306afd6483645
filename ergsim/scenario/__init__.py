"""Scenario files: YAML → typed, validated objects (SI units, angles in rad).

>>> scenario = load_scenario("scenarios/exp1.yaml", overrides=["erg.eta=0.02"])  # doctest: +SKIP

Includes are deep-merged underneath the including file, ``--set`` overrides go on top, every
key is checked and every problem is reported with its file, line and key path
(:class:`ScenarioError`); warnings are kept in ``Scenario.warnings``.
"""

from __future__ import annotations

from ergsim.scenario.errors import Problem, ScenarioError
from ergsim.scenario.loader import load_scenario, parse_override
from ergsim.scenario.motion import (
    HumanPartSpec,
    HumanSpec,
    PerceptionSpec,
    PlateSpec,
    PoseKeyframe,
    PoseReferenceSpec,
    TraceSpec,
)
from ergsim.scenario.schema import (
    CylinderSpec,
    ErgSpec,
    Expectation,
    JointStep,
    LimitsSpec,
    ObstaclesSpec,
    PayloadSpec,
    PredictionSpec,
    Rates,
    ReferenceSpec,
    RobotSpec,
    Scenario,
    SphereSpec,
    TermSpec,
    WallSpec,
)

__all__ = [
    "CylinderSpec",
    "ErgSpec",
    "Expectation",
    "HumanPartSpec",
    "HumanSpec",
    "JointStep",
    "LimitsSpec",
    "ObstaclesSpec",
    "PayloadSpec",
    "PerceptionSpec",
    "PlateSpec",
    "PoseKeyframe",
    "PoseReferenceSpec",
    "PredictionSpec",
    "Problem",
    "Rates",
    "ReferenceSpec",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "SphereSpec",
    "TermSpec",
    "TraceSpec",
    "WallSpec",
    "load_scenario",
    "parse_override",
]
