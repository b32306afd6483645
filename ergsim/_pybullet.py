"""PyBullet, imported without the "pybullet build time" banner it prints on standard error.

The C extension writes the banner to file descriptor 2 when it is imported; ergsim's
commands keep stderr for progress and real problems, so the import runs with fd 2 pointed
at /dev/null (and restored at once, also if the import fails).
"""

from __future__ import annotations

import os
import sys


def _import_quietly():
    # The import is this module's purpose: PyBullet prints its build time on stderr when imported,
    # so it is imported here with stderr pointed at /dev/null.
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (AttributeError, OSError, ValueError):  # no real stderr (embedded interpreters)
        import pybullet

        return pybullet
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


pybullet = _import_quietly()
