"""plot_logs: the files it writes, where, what it skips, and the errors it raises."""

from __future__ import annotations

import shutil

import pytest

from ergsim.errors import ParameterError
from ergsim.log import LogError
from ergsim.plot import FIGURES, plot_logs

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "svg": b"<?xml", "pdf": b"%PDF"}


def test_png_into_figures_next_to_the_log_by_default(runs, tmp_path):
    log = tmp_path / "run" / runs.wall.log.name
    log.parent.mkdir()
    shutil.copy(runs.wall.log, log)
    written = plot_logs([log])
    assert written == [log.parent / "figures" / f"{name}.png" for name in FIGURES]
    assert written.skipped == {}
    for path in written:
        data = path.read_bytes()
        assert data.startswith(MAGIC["png"])
        assert 10_000 < len(data) < 500_000, f"{path.name}: {len(data)} bytes"
    assert not list(log.parent.joinpath("figures").glob(".*partial*"))


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_formats_into_out_dir(runs, tmp_path, fmt):
    out = tmp_path / "figs"
    written = plot_logs([runs.wall.log], out_dir=out, fmt=fmt, figures=["dsm", "clearances"])
    assert written == [out / f"dsm.{fmt}", out / f"clearances.{fmt}"]
    for path in written:
        assert path.read_bytes().startswith(MAGIC[fmt])
    assert sorted(p.name for p in out.iterdir()) == [f"clearances.{fmt}", f"dsm.{fmt}"]


def test_figures_with_nothing_to_show_are_skipped(runs, tmp_path):
    """ERG off: no DSM and no compute time; the other figures are drawn."""
    written = plot_logs([runs.off.log], out_dir=tmp_path)
    assert set(written.skipped) == {"dsm", "compute_time"}
    assert "ERG off" in written.skipped["dsm"]
    assert [p.name for p in written] == [f"{n}.png" for n in FIGURES if n not in written.skipped]
    assert not (tmp_path / "dsm.png").exists()
    only = plot_logs([runs.off.log], out_dir=tmp_path / "only", figures=["compute_time"])
    assert list(only) == [] and set(only.skipped) == {"compute_time"}


def test_several_logs_overlay_into_one_file_per_figure(runs, tmp_path):
    written = plot_logs([runs.wall.log, runs.nodsm.log], out_dir=tmp_path, figures=["joint_references", "dsm"])
    assert [p.name for p in written] == ["joint_references.png", "dsm.png"]


def test_truncated_log_is_plotted(runs, tmp_path):
    written = plot_logs([runs.truncated.log], out_dir=tmp_path, figures=["joint_references", "dsm"])
    assert len(written) == 2 and all(p.stat().st_size > 0 for p in written)


def test_empty_garbage_and_missing_files_raise_log_error_naming_the_file(tmp_path):
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"this is not an MCAP file at all" * 10)
    missing = tmp_path / "missing.mcap"
    for path in (empty, garbage, missing):
        with pytest.raises(LogError, match=path.name):
            plot_logs([path], out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_bad_format_and_figure_name_raise_parameter_error(runs, tmp_path):
    with pytest.raises(ParameterError, match="bmp"):
        plot_logs([runs.wall.log], out_dir=tmp_path, fmt="bmp")
    with pytest.raises(ParameterError, match="nonsense"):
        plot_logs([runs.wall.log], out_dir=tmp_path, figures=["dsm", "nonsense"])
    with pytest.raises(ParameterError):
        plot_logs([], out_dir=tmp_path)
    assert not list(tmp_path.iterdir())
