"""The core's types (make lint runs mypy with pyproject.toml's [tool.mypy]): the tree passes, and
a type error or an unannotated function added to a core module fails it."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.paths import ROOT

MYPY = Path(sys.executable).with_name("mypy")
pytestmark = [
    pytest.mark.skipif(not MYPY.exists(), reason="mypy is not installed next to this Python"),
    pytest.mark.xdist_group("mypy"),
]


def mypy(root: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(MYPY), "--no-incremental", "--cache-dir", "/dev/null"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_the_core_type_checks() -> None:
    done = mypy(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Success: no issues found" in done.stdout


@pytest.mark.parametrize(
    ("added", "error"),
    [
        ("def half(x: float) -> str:\n    return x / 2\n", "[return-value]"),
        ("def half(x):\n    return x / 2\n", "[no-untyped-def]"),
    ],
    ids=["wrong_return_type", "unannotated"],
)
def test_a_type_error_in_the_core_fails(tmp_path: Path, added: str, error: str) -> None:
    shutil.copytree(ROOT / "ergsim", tmp_path / "ergsim", ignore=shutil.ignore_patterns("__pycache__", "*.so"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    checks = tmp_path / "ergsim" / "checks.py"
    checks.write_text(checks.read_text(encoding="utf-8") + "\n\n" + added, encoding="utf-8")
    done = mypy(tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "ergsim/checks.py" in done.stdout and error in done.stdout, done.stdout
