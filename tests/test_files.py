"""Reading a file a user named (ergsim.files): regular files under a limit only, never blocking."""

import os
import socket
from pathlib import Path

import pytest

from ergsim import files
from ergsim.errors import excerpt, listing

pytestmark = pytest.mark.timeout(30)  # a read that blocks fails the test instead of hanging the suite


def refused(path, kind="scenario", limit=None) -> files.FileRefused:
    with pytest.raises(files.FileRefused) as info:
        files.read_bytes(path, kind, limit)
    assert info.value.path == str(path)
    assert str(info.value) == f"{path}: {info.value.reason}"
    return info.value


def test_a_regular_file_is_read_whole(tmp_path: Path) -> None:
    path = tmp_path / "a.yaml"
    path.write_bytes(b"name: a\r\nduration: 1\n")
    assert files.read_bytes(path, "scenario") == b"name: a\r\nduration: 1\n"
    assert files.read_text(path, "scenario") == "name: a\nduration: 1\n"  # as open() reads text
    assert files.read_text(path, "scenario", newline="") == "name: a\r\nduration: 1\n"
    assert files.check_file(path, "scenario") == 21


def test_a_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)  # nobody writes to it: opening it for reading would block
    assert refused(fifo).reason == "a FIFO (named pipe), not a regular file"
    with pytest.raises(files.FileRefused, match="FIFO"):
        files.check_file(fifo, "trace")


def test_a_symlink_to_a_fifo_is_refused(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "link.csv").symlink_to(tmp_path / "pipe")
    assert "FIFO" in refused(tmp_path / "link.csv", "trace").reason


def test_devices_directories_and_sockets_are_refused(tmp_path: Path) -> None:
    assert refused("/dev/zero").reason == "a character device, not a regular file"
    assert refused("/dev/null", "log").reason == "a character device, not a regular file"
    assert refused(tmp_path).reason == "a directory, not a regular file"
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(tmp_path / "s"))
        assert refused(tmp_path / "s").reason == "a socket, not a regular file"
    finally:
        server.close()


def test_a_file_above_the_limit_is_refused_naming_its_size_and_the_limit(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_bytes(b"x" * (2 * files.LIMITS["scenario"]))
    reason = "too large: 512 KiB, above the limit of 256 KiB for scenario, include and sweep files"
    assert refused(path).reason == reason
    path.write_bytes(b"x" * 3000)
    assert refused(path, "trace", limit=2048).reason == "too large: 2.9 KiB, above the limit of 2 KiB for trace files"
    path.write_bytes(b"x" * 2048)
    assert len(files.read_bytes(path, "trace", limit=2048)) == 2048  # the limit itself is allowed


def test_missing_unreadable_and_odd_names(tmp_path: Path) -> None:
    assert refused(tmp_path / "nope.yaml").reason == "No such file or directory"
    assert refused(str(tmp_path / "a\0b")).reason == "the name holds a NUL character"
    assert "too long" in refused("x" * 5000).reason.lower()
    with pytest.raises(ValueError, match="unknown kind"):
        files.read_bytes(tmp_path, "picture")


def test_text_that_is_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "a.yaml"
    path.write_bytes(b"name: \xff\n")
    with pytest.raises(files.FileRefused, match=r"not UTF-8 text \(byte 6: b'\\xff'\)"):
        files.read_text(path, "scenario")


def test_every_kind_has_a_limit_in_the_cli_page() -> None:
    page = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text(encoding="utf-8")
    for kind, limit in files.LIMITS.items():
        assert f"| {kind} | {files.size_text(limit)} |" in page, kind


def test_sizes_as_messages_write_them() -> None:
    assert files.size_text(1) == "1 byte"
    assert files.size_text(512) == "512 bytes"
    assert files.size_text(9_494_561) == "9.1 MiB"
    assert files.size_text(files.GIB) == "1 GiB"


def test_excerpts_of_values() -> None:
    assert excerpt("time") == "'time'"
    long = "time,a,b\n0.0,0.63" + "1" * 9_494_544
    shown = excerpt(long)
    assert shown.startswith("a string of 9494561 characters: 'time,a,b\\n0.0,0.63")
    assert shown.endswith("…'") and len(shown) < 110
    assert excerpt(10**5000) == "an integer of 5001 digits"  # Python refuses to write it out
    assert excerpt(-(10**99)) == "a negative integer of 100 digits"
    assert excerpt(12345) == "12345"
    assert excerpt(list(range(3000))).startswith("a list of 3000 items: [0, 1, 2")
    assert excerpt({i: i for i in range(100)}).startswith("a dict of 100 keys: {0: 0")
    assert len(excerpt(b"\x00" * 10_000)) < 110
    assert listing(["a", "b"]) == "'a', 'b'"
    assert listing([str(i) for i in range(300)]).endswith("'11', … and 288 more")
    assert listing([]) == "(none)"
