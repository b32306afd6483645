"""Scenario files: YAML → typed, validated objects (SI units, angles in rad).

>>> scenario = load_scenario("scenarios/exp1.yaml", overrides=["erg.eta=0.02"])  # doctest: +SKIP

Includes are deep-merged underneath the including file, ``--set`` overrides go on top, every
key is checked and every problem is reported with its file, line and key path
(:class:`ScenarioError`); warnings are kept in ``Scenario.warnings``.

The names below are imported on first use, so that a module needing only the messages
(:mod:`ergsim.scenario.errors`) does not load the whole schema.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_WHERE = {
    "Problem": "errors",
    "ScenarioError": "errors",
    "ScenarioBase": "loader",
    "load_scenario": "loader",
    "parse_key_path": "loader",
    "parse_override": "loader",
    "scenario_from_document": "loader",
    "HumanPartSpec": "motion",
    "HumanSpec": "motion",
    "PerceptionSpec": "motion",
    "PlateSpec": "motion",
    "PoseKeyframe": "motion",
    "PoseReferenceSpec": "motion",
    "TraceSpec": "motion",
    "ErgSpec": "schema",
    "Expectation": "expect",
    "JointStep": "schema",
    "LimitsSpec": "schema",
    "ObstaclesSpec": "schema",
    "PayloadSpec": "schema",
    "PlantSpec": "plant",
    "PredictionSpec": "schema",
    "Rates": "schema",
    "ReferenceSpec": "schema",
    "RobotSpec": "schema",
    "Scenario": "schema",
    "TermSpec": "schema",
}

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

if TYPE_CHECKING:
    from ergsim.scenario.errors import Problem, ScenarioError
    from ergsim.scenario.expect import Expectation
    from ergsim.scenario.loader import (
        ScenarioBase,
        load_scenario,
        parse_key_path,
        parse_override,
        scenario_from_document,
    )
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


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
