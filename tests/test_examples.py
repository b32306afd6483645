"""The library example runs and its robot stays within every limit."""

import runpy

from tests.paths import ROOT


def test_erg_ticks_example(capsys):
    runpy.run_path(str(ROOT / "examples" / "erg_ticks.py"), run_name="__main__")
    output = capsys.readouterr().out
    assert "Exp 1, first 0.3 s" in output
    assert output.count("Δ=") == 30
    assert "limits exceeded: none" in output
