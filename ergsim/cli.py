"""The ``ergsim`` command line."""

from __future__ import annotations

import click

from ergsim import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="ergsim")
def main() -> None:
    """ergsim: simulate the trajectory-based Explicit Reference Governor on the Panda."""
