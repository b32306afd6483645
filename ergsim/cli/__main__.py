"""``python -m ergsim.cli``: the ``ergsim`` command (``ergsim bench --whole`` starts its runs so)."""

from ergsim.cli import entry

entry()
