"""docs/scenario-reference.md is generated from the models: it is current, and says what they say."""

from __future__ import annotations

from ergsim.scenario import reference

from .helpers import ROOT


def test_the_scenario_reference_is_current() -> None:
    text = (ROOT / "docs" / "scenario-reference.md").read_text(encoding="utf-8")
    assert text == reference.render(), "docs/scenario-reference.md is not current: python -m ergsim.scenario.reference"
    assert reference.main(["--check"]) == 0


def test_the_reference_gives_each_key_its_unit_bounds_and_default() -> None:
    rows = {
        row.split(" | ")[0].strip("| `"): row.split(" | ")[1:]
        for row in reference.render().splitlines()
        if row.startswith("| `")
    }
    assert rows["obstacles.walls[i].zeta"][:3] == ["m", "number > 0", "required"]
    assert rows["rates.erg"][:3] == ["Hz", "number > 0", "`100`"]
    assert rows["erg.prediction.steps"][1].startswith("integer ≥ 1, ≤ 100000")
    assert rows["erg.eta"][2] == "required when on"
    assert "erg.torque.delta" not in rows and "erg.joint_position.delta" in rows  # the keys each term takes
    assert rows["plant.torque_interface.packet_loss"][1].startswith("number ≥ 0, < 1")
