"""The exit codes of every ``ergsim`` command, defined once."""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """What an ``ergsim`` command's exit status means."""

    #: everything asked for was done and every check passed
    OK = 0
    #: an expectation or check failed, or a run failed (its log and summary say why)
    FAILED = 1
    #: bad input: the message names the file, the key path and what is wrong; nothing is written
    BAD_INPUT = 2
    #: interrupted (Ctrl-C, SIGTERM): every log is finalised as interrupted, finished rows are kept
    INTERRUPTED = 130


OK, FAILED, BAD_INPUT, INTERRUPTED = ExitCode.OK, ExitCode.FAILED, ExitCode.BAD_INPUT, ExitCode.INTERRUPTED
