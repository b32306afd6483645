"""Loading ``ergsim._native``, the compiled module (the ERG kernel, the log's joint-state block and
message encoders), once per process: the module, or None and why it is not built here. The ERG
(:mod:`ergsim.erg.native`) and the log (:mod:`ergsim.log.writer`) both load it through here."""

from __future__ import annotations

from typing import Any

_module: Any = None
_unavailable: str | None = None
_loaded = False


def native_module() -> Any:
    """``ergsim._native``, or None if it is not built here (:func:`unavailable_reason` says why)."""
    global _module, _unavailable, _loaded
    if not _loaded:
        _loaded = True
        try:
            import pinocchio  # noqa: F401  (loads the pin wheel's libraries, for an editable install)

            from ergsim import _native

            _module = _native
        except ImportError as error:
            _unavailable = f"the compiled kernel ergsim._native is not built ({error})"
    return _module


def unavailable_reason() -> str | None:
    """Why the compiled module cannot be loaded, or None if it can."""
    native_module()
    return _unavailable
