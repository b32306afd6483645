"""The import contracts of .importlinter (make lint): kept by the tree as it is, broken by a
back-import added to a copy of it (a core module importing an adapter, the core importing a file
format, a cycle between two packages)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.paths import ROOT

LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
pytestmark = pytest.mark.skipif(not LINT_IMPORTS.exists(), reason="import-linter is not installed next to this Python")

#: The copy's package name: the editable install maps ``ergsim`` to this work tree whatever
#: PYTHONPATH says, so the copy is analysed under a name of its own.
COPY = "ergsim_copy"


def lint(root: Path, env_path: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = None if env_path is None else {"PYTHONPATH": str(env_path), "PATH": "/usr/bin:/bin"}
    return subprocess.run(
        [str(LINT_IMPORTS), "--config", str(root / ".importlinter"), "--no-cache"],
        cwd=root,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def copy_with(tmp_path: Path, module: str, line: str) -> Path:
    """The package and its contracts copied under :data:`COPY`, with ``line`` added at the top of
    ``module`` (a path inside the package)."""
    word = re.compile(r"\bergsim\b")
    target = tmp_path / COPY
    shutil.copytree(ROOT / "ergsim", target, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
    for path in target.rglob("*.py"):
        path.write_text(word.sub(COPY, path.read_text(encoding="utf-8")), encoding="utf-8")
    (tmp_path / ".importlinter").write_text(
        word.sub(COPY, (ROOT / ".importlinter").read_text(encoding="utf-8")), encoding="utf-8"
    )
    edited = target / module
    edited.write_text(word.sub(COPY, line) + "\n" + edited.read_text(encoding="utf-8"), encoding="utf-8")
    return tmp_path


def test_the_tree_keeps_every_contract() -> None:
    done = lint(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


def test_an_unchanged_copy_keeps_every_contract(tmp_path: Path) -> None:
    root = copy_with(tmp_path, "robot/__init__.py", "")
    done = lint(root, root)
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.mark.parametrize(
    ("module", "line", "broken"),
    [
        ("robot/__init__.py", "import ergsim.sim", "Commands on adapters on the core: imports point down BROKEN"),
        (
            "erg/geometry.py",
            "import yaml",
            "The core imports no file format, simulator, log, viewer or command line BROKEN",
        ),
        ("log/primitives.py", "import ergsim.obstacles", "No import cycle between the modules of any package BROKEN"),
    ],
    ids=["core_imports_an_adapter", "core_imports_yaml", "log_obstacles_cycle"],
)
def test_a_back_import_breaks_a_contract(tmp_path: Path, module: str, line: str, broken: str) -> None:
    root = copy_with(tmp_path, module, line)
    done = lint(root, root)
    assert done.returncode == 1, done.stdout + done.stderr
    assert broken in done.stdout, done.stdout
