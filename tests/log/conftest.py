"""Fixtures of the log tests: RunLogs in tmp_path, and Foxglove's published schemas."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ergsim.erg.native import native_module
from ergsim.log import RunLog, writer
from tests.log.helpers import FOXGLOVE_SCHEMAS, NAMES, RESOLVED_YAML, SOURCE_YAML, VERSIONS


def load_foxglove_schema(name: str) -> dict:
    """Foxglove's own <name>.json (e.g. "SceneUpdate"), or a skip when ../shared/foxglove-schemas is absent."""
    path = FOXGLOVE_SCHEMAS / f"{name}.json"
    if not path.is_file():
        pytest.skip(f"Foxglove's schemas are not available: {path} does not exist (a clone without ../shared)")
    return json.loads(path.read_text())


@pytest.fixture
def foxglove_schema():
    """A loader of Foxglove's published schemas by name; skips the test when they are absent."""
    return load_foxglove_schema


@pytest.fixture
def foxglove_log_schema() -> dict:
    """Foxglove's own Log.json, or a skip when ../shared/foxglove-schemas is absent."""
    return load_foxglove_schema("Log")


@pytest.fixture(params=["compiled", "python"])
def compiled(request, monkeypatch) -> str:
    """Which path the log writes through: the compiled block and encoders (ergsim._native), or
    the Python path alone (as where the module is not built)."""
    if request.param == "compiled" and native_module() is None:
        pytest.skip("the compiled kernel is not built")
    if request.param == "python":
        monkeypatch.setattr(writer, "compiled_module", lambda: None)
    return request.param


@pytest.fixture
def source_file(tmp_path: Path) -> Path:
    path = tmp_path / "scenarios" / "sample.yaml"
    path.parent.mkdir()
    path.write_bytes(SOURCE_YAML)
    return path


@pytest.fixture
def new_log(tmp_path: Path, source_file: Path):
    """A factory of RunLogs under tmp_path/out/, declaring the sample run's names (helpers.NAMES)."""

    def make(name: str = "sample.mcap") -> RunLog:
        return RunLog(tmp_path / "out" / name, "sample", RESOLVED_YAML, source_file, VERSIONS, **NAMES)

    return make
