"""Reading a file a user named: only a regular file, only up to a size limit, never blocking.

Every file ergsim reads because a user named it — a scenario file, an ``include:``, a CSV or
C3D trace, a sweep file, a run log — goes through :func:`read_bytes` / :func:`read_text` (or,
for a library that opens the file itself, :func:`check_file`). A directory, a device
(``/dev/zero``), a FIFO or a socket is refused before it is opened, by what ``stat`` says, with
a message naming the path and what it is; so is a file above the limit of its kind
(:data:`LIMITS`, stated in the README). The file is opened with ``O_NONBLOCK`` and checked again
on the open descriptor, so a path that turns into a FIFO between the two checks does not block
either; at most limit + 1 bytes are read, so a file that grows meanwhile is refused too.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ergsim.errors import ErgsimError

KIB = 1024
MIB = 1024 * KIB
GIB = 1024 * MIB

LIMITS: dict[str, int] = {
    "scenario": 256 * KIB,  # a scenario file, an include, a sweep file (YAML; read at about 25 KiB/s)
    "trace": 256 * MIB,  # a CSV or C3D marker trace
    "log": 2 * GIB,  # an MCAP run log (read whole into memory)
    "rows": 1 * GIB,  # a sweep's rows (rows.jsonl, rows.parquet) and its sweep.json
}
"""The largest file of each kind ergsim reads, in bytes."""

#: The configuration files shipped in the package (the repo's ``configs/`` is this folder): the
#: Panda, the paper's ERG, ergsim's default, the tightenings. A scenario names one by its stem
#: (``include: paper``); a scenario file without ``include:`` gets :data:`DEFAULT_CONFIG`.
CONFIGS = Path(__file__).resolve().parent / "configs"
DEFAULT_CONFIG = "default"


def config_names() -> list[str]:
    """The names ``include:`` accepts for the shipped configurations (their files' stems)."""
    return sorted(path.stem for path in CONFIGS.glob("*.yaml"))


def is_config_name(name: str) -> bool:
    """Whether ``name`` reads as a shipped configuration's name (a bare stem such as ``paper``),
    not as a path."""
    return not ("/" in name or os.sep in name or name.endswith((".yaml", ".yml")))


def named_config(name: str) -> Path | None:
    """The shipped configuration ``name`` names (a bare stem such as ``paper``), else None (a path)."""
    if not is_config_name(name):
        return None
    path = CONFIGS / f"{name}.yaml"
    return path if path.is_file() else None


class FileRefused(ErgsimError):
    """A file a user named cannot be read: missing, not a regular file, too large, unreadable.

    ``str()`` is ``"<path>: <reason>"``; the reason reads after "cannot read ...: ", e.g. ``"a
    character device, not a regular file"``, ``"too large: 9.1 MiB, above the limit of 1 MiB
    for scenario, include and sweep files"``, ``"No such file or directory"``. Callers put it
    into their own error (a scenario problem, a :class:`~ergsim.human.TraceError`, a
    :class:`~ergsim.log.LogError`).

    Attributes:
        path: the path as given.
        reason: what is wrong, without the path.
    """

    def __init__(self, path: str | os.PathLike[str], reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")

    def __reduce__(self) -> tuple[type[FileRefused], tuple[str, str]]:
        return (type(self), (self.path, self.reason))


def size_text(size: int) -> str:
    """A size in bytes as a message writes it: ``"512 bytes"``, ``"9.1 MiB"``, ``"1 MiB"``."""
    if size < KIB:
        return f"{size} bytes" if size != 1 else "1 byte"
    for unit, scale in (("GiB", GIB), ("MiB", MIB), ("KiB", KIB)):
        if size >= scale:
            value = size / scale
            return f"{value:.0f} {unit}" if value == int(value) else f"{value:.1f} {unit}"
    raise AssertionError(size)  # pragma: no cover


def _what(mode: int) -> str:
    """What a file that is not a regular one is."""
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _refuse_kind(path: str | os.PathLike[str], mode: int, kind: str) -> None:
    if not stat.S_ISREG(mode):
        what = _what(mode)
        raise FileRefused(path, what if what == "not a regular file" else f"{what}, not a regular file")


def _refuse_size(path: str | os.PathLike[str], size: int, kind: str, limit: int) -> None:
    if size > limit:
        raise FileRefused(
            path, f"too large: {size_text(size)}, above the limit of {size_text(limit)} for {_noun(kind)}"
        )


def _noun(kind: str) -> str:
    return {
        "scenario": "scenario, include and sweep files",
        "trace": "trace files",
        "log": "run logs",
        "rows": "a sweep's rows",
    }.get(kind, f"{kind} files")


def _limit(kind: str, limit: int | None) -> int:
    if limit is not None:
        return limit
    if kind not in LIMITS:
        raise ValueError(f"unknown kind of file {kind!r}; expected one of {', '.join(LIMITS)}")
    return LIMITS[kind]


def _reason(error: OSError | ValueError) -> str:
    if isinstance(error, ValueError):
        return "the name holds a NUL character"
    return error.strerror or str(error)


def check_file(path: str | os.PathLike[str], kind: str, limit: int | None = None) -> int:
    """Check, without opening it, that ``path`` is a regular file of at most the ``kind``'s
    limit (or ``limit``) bytes; returns its size. For libraries that open a file themselves
    (ezc3d, pyarrow).

    Raises:
        FileRefused: missing or unreadable, not a regular file, or too large.
    """
    limit = _limit(kind, limit)
    try:
        info = os.stat(path)
    except (OSError, ValueError) as error:  # ValueError: a NUL character in the name
        raise FileRefused(path, _reason(error)) from error
    _refuse_kind(path, info.st_mode, kind)
    _refuse_size(path, info.st_size, kind, limit)
    if not os.access(path, os.R_OK):
        raise FileRefused(path, "Permission denied")
    return info.st_size


def read_bytes(path: str | os.PathLike[str], kind: str, limit: int | None = None, head: int | None = None) -> bytes:
    """The content of the regular file ``path``, at most the ``kind``'s limit (or ``limit``) bytes;
    only its first ``head`` bytes if given (a file format's header).

    ``kind`` is a key of :data:`LIMITS`. Never blocks: a FIFO, a device or a directory is
    refused by ``stat`` before it is opened, and the file is opened with ``O_NONBLOCK`` and
    checked again on its descriptor.

    Raises:
        FileRefused: missing or unreadable, not a regular file, or too large.
    """
    limit = _limit(kind, limit)
    wanted = limit + 1 if head is None else min(head, limit + 1)
    check_file(path, kind, limit)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        descriptor = os.open(path, flags)
    except OSError as error:
        raise FileRefused(path, _reason(error)) from error
    try:
        info = os.fstat(descriptor)
        _refuse_kind(path, info.st_mode, kind)  # replaced since the stat above
        _refuse_size(path, info.st_size, kind, limit)
        chunks: list[bytes] = []
        total = 0
        while total < wanted:
            chunk = os.read(descriptor, min(wanted - total, 4 * MIB))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as error:
        raise FileRefused(path, _reason(error)) from error
    finally:
        os.close(descriptor)
    _refuse_size(path, total, kind, limit)  # grew while it was read
    return b"".join(chunks)


def read_text(
    path: str | os.PathLike[str],
    kind: str,
    limit: int | None = None,
    encoding: str = "utf-8",
    newline: str | None = None,
) -> str:
    """:func:`read_bytes` decoded in ``encoding``; ``newline`` as ``open()`` takes it: None turns
    ``\\r\\n`` and ``\\r`` into ``\\n``, ``""`` leaves line ends as they are (for the csv module).

    Raises:
        FileRefused: as :func:`read_bytes`, or the bytes are not text in ``encoding`` (the
            message says where the first bad byte is).
    """
    data = read_bytes(path, kind, limit)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as error:
        raise FileRefused(
            path, f"not {encoding.upper()} text (byte {error.start}: {data[error.start : error.start + 1]!r})"
        ) from error
    return text.replace("\r\n", "\n").replace("\r", "\n") if newline is None else text
