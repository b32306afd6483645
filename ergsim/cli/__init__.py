"""The ``ergsim`` command line: one module per command, and the only part of ergsim that parses
arguments, prints to the console and exits (exit codes: :mod:`ergsim.cli.exit_codes`; 0 ok;
1 an expectation or check failed, or a run failed; 2 bad input, the message naming the file,
the key path and what is wrong, nothing written; 130 interrupted)."""

from __future__ import annotations

import importlib
import signal
import sys

import click

from ergsim import __version__
from ergsim.cli.exit_codes import BAD_INPUT
from ergsim.errors import ErgsimError, terminate_as_interrupt

#: Every command, by name: its module of :mod:`ergsim.cli` (``ergsim.cli.<name>``, whose
#: ``command`` it is). A command's module, and what it imports, loads when it runs (or for --help).
COMMANDS = (
    "new", "run", "validate", "plot", "replay", "bench", "campaign", "compare", "export", "metrics", "sweep",
)  # fmt: skip


class _Commands(click.Group):
    """The commands of :data:`COMMANDS`, each imported when it is asked for."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        command: click.Command = importlib.import_module(f"ergsim.cli.{cmd_name}").command
        return command


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="ergsim")
def main() -> None:
    """ergsim: simulate the trajectory-based Explicit Reference Governor on a Franka Panda.

    \b
    Examples:
      ergsim run scenarios/exp3_wall_with_dsm.yaml
      ergsim replay scenarios -j 2
    """


def entry() -> None:
    """Console entry point: library errors that escape become exit code 2 with their message;
    SIGTERM is handled as Ctrl-C (runs stop at a tick's end with finalised logs, exit 130)."""
    signal.signal(signal.SIGTERM, terminate_as_interrupt)
    try:
        main()
    except ErgsimError as error:
        click.echo(f"error: {error}", err=True)
        sys.exit(BAD_INPUT)


__all__ = ["entry", "main"]
