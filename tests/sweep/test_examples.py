"""The shipped sweeps (sweeps/*.yaml) are valid: every case validates as a scenario."""

from __future__ import annotations

import pytest

from ergsim.sweep.cases import file_cases
from ergsim.sweep.spec import read_sweep
from tests.paths import ROOT

SWEEPS = sorted((ROOT / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("path", SWEEPS, ids=[p.stem for p in SWEEPS])
def test_shipped_sweeps_validate(path) -> None:
    spec = read_sweep(path)
    cases, _ = file_cases(spec)
    assert len(cases) == spec.size >= 2
    assert spec.metrics and spec.description


def test_every_shipped_sweep_is_documented() -> None:
    """Each sweeps/*.yaml is described by name in docs/ (what it sweeps and what it found)."""
    docs = "\n".join(page.read_text(encoding="utf-8") for page in (ROOT / "docs").glob("*.md"))
    assert SWEEPS
    missing = [p.name for p in SWEEPS if f"sweeps/{p.name}" not in docs]
    assert not missing, f"not described in docs/: {missing}"
