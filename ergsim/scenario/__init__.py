"""Scenario files: YAML → typed, validated objects (SI units, angles in rad).

>>> scenario = load_scenario("scenarios/exp1.yaml", overrides=["erg.eta=0.02"])  # doctest: +SKIP

Includes are merged underneath, ``--set`` overrides on top; every problem is reported with its
file, line and key path (:class:`ScenarioError`), warnings kept in ``Scenario.warnings``. Every
key: docs/scenario-reference.md.
"""

from __future__ import annotations

from ergsim.scenario.errors import Problem, ScenarioError
from ergsim.scenario.expect import Expectation
from ergsim.scenario.loader import ScenarioBase, load_scenario, parse_key_path, parse_override, scenario_from_document
from ergsim.scenario.motion import (
    HumanPartSpec,
    HumanSpec,
    PerceptionSpec,
    PlateSpec,
    PoseKeyframe,
    PoseReferenceSpec,
    TraceSpec,
)
from ergsim.scenario.plant import PlantSpec
from ergsim.scenario.schema import (
    ErgSpec,
    JointStep,
    LimitsSpec,
    ObstaclesSpec,
    PayloadSpec,
    PredictionSpec,
    Rates,
    ReferenceSpec,
    RobotSpec,
    Scenario,
    TermSpec,
)

__all__ = [
    "ErgSpec",
    "Expectation",
    "HumanPartSpec",
    "HumanSpec",
    "JointStep",
    "LimitsSpec",
    "ObstaclesSpec",
    "PayloadSpec",
    "PerceptionSpec",
    "PlantSpec",
    "PlateSpec",
    "PoseKeyframe",
    "PoseReferenceSpec",
    "PredictionSpec",
    "Problem",
    "Rates",
    "ReferenceSpec",
    "RobotSpec",
    "Scenario",
    "ScenarioBase",
    "ScenarioError",
    "TermSpec",
    "TraceSpec",
    "load_scenario",
    "parse_key_path",
    "parse_override",
    "scenario_from_document",
]
