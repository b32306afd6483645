"""The Rust ``mcap`` crate (an independent MCAP implementation, crates.io) reads every message,
metadata record and attachment of a new log, and of one of the older format, as the Python readers
do: tests/log/rust_reader is a small program over the crate, built here with cargo.

Skipped, with the reason, where cargo is not installed or the crates cannot be fetched (a clone
without a Rust toolchain or offline); the build goes to ~/.cache/ergsim/rust_reader (the first
build takes a few minutes, later ones reuse it)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader

from tests.log.helpers import OLD_FORMAT, write_sample

CRATE = Path(__file__).resolve().parent / "rust_reader"
TARGET = Path.home() / ".cache" / "ergsim" / "rust_reader"
BINARY = TARGET / "release" / "ergsim-log-check"


@pytest.fixture(scope="module")
def rust_reader() -> Path:
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not installed: the Rust mcap crate's reader cannot be built")
    manifest = ["--manifest-path", str(CRATE / "Cargo.toml")]
    fetched = subprocess.run([cargo, "fetch", "--locked", *manifest], capture_output=True, text=True, timeout=600)
    if fetched.returncode != 0:
        pytest.skip(f"cargo cannot fetch the mcap crate (offline?): {fetched.stderr.strip()[-400:]}")
    built = subprocess.run(
        [cargo, "build", "--release", "--offline", "--locked", *manifest, "--target-dir", str(TARGET)],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert built.returncode == 0, built.stderr[-2000:]
    return BINARY


def fnv1a(data: bytes) -> str:
    value = 0xCBF29CE484222325
    for byte in data:
        value = ((value ^ byte) * 0x100000001B3) % (1 << 64)
    return f"{value:016x}"


def rust_view(binary: Path, log: Path) -> dict[str, list]:
    done = subprocess.run([str(binary), str(log)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    out: dict[str, list] = {"message": [], "statistics": [], "metadata": [], "attachment": [], "count": []}
    for line in done.stdout.splitlines():
        kind, *fields = line.split("\t")
        out[kind].append(tuple(fields))
    return out


def python_view(log: Path) -> dict[str, list]:
    with log.open("rb") as f:
        reader = make_reader(f)
        messages = [
            (
                channel.topic,
                schema.name,
                schema.encoding,
                channel.message_encoding,
                str(m.log_time),
                str(m.publish_time),
                str(len(m.data)),
                fnv1a(bytes(m.data)),
            )
            for schema, channel, m in reader.iter_messages(log_time_order=False)
        ]
        summary = reader.get_summary()
        metadata = [(m.name, str(len(m.metadata))) for m in reader.iter_metadata()]
        attachments = [
            (a.name, a.media_type, str(len(a.data)), fnv1a(bytes(a.data))) for a in reader.iter_attachments()
        ]
    s = summary.statistics
    stats = [tuple(str(v) for v in (s.message_count, s.schema_count, s.channel_count, s.attachment_count,
                                    s.metadata_count, s.chunk_count))]  # fmt: skip
    return {"message": messages, "statistics": stats, "metadata": metadata, "attachment": attachments}


def check(binary: Path, log: Path) -> dict[str, list]:
    rust, python = rust_view(binary, log), python_view(log)
    assert sorted(rust["message"]) == sorted(python["message"])  # every message, byte for byte
    assert len(rust["message"]) == int(rust["statistics"][0][0]) > 0
    for key in ("statistics", "metadata", "attachment"):
        assert rust[key] == python[key], key
    return rust


def test_the_rust_crate_reads_every_record_of_a_new_log(rust_reader, new_log) -> None:
    log = new_log()
    write_sample(log, ticks=1500, nonfinite=True)
    rust = check(rust_reader, log.close("completed"))
    assert {(name, encoding) for _, name, encoding, *_ in rust["message"]} == {
        ("ergsim.JointState", "protobuf"),
        ("ergsim.ErgState", "protobuf"),
        ("ergsim.Clearance", "protobuf"),
        ("foxglove.Log", "protobuf"),
        ("foxglove.SceneUpdate", "protobuf"),
        ("foxglove.FrameTransforms", "protobuf"),
    }
    assert [name for name, _ in rust["metadata"]] == ["scenario", "channels", "run"]


def test_the_rust_crate_reads_a_real_run_and_an_old_log(rust_reader, tmp_path) -> None:
    from ergsim.logged_run import run_scenario
    from ergsim.scenario import load_scenario
    from tests.paths import SCENARIOS

    scenario = load_scenario(SCENARIOS / "exp5_human_static_reference.yaml", ["duration=0.2", "name=rust_check"])
    result = run_scenario(scenario, tmp_path)
    rust = check(rust_reader, result.log)
    counts = dict(rust["count"])
    assert counts["/scene/robot"] == counts["/scene/body"] == "1" and counts["/tf"] == "20"
    check(rust_reader, OLD_FORMAT / "old_format_exp5_0.1s.mcap")
