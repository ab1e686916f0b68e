"""Optional dependencies: which extras are installed, and what a command says when one is missing.

Responsibility: answer "is this library installed?" without importing it (``importlib.util.find_spec``,
so asking costs no start-up time), and word the two things a command does without it
(docs/install.md): where a fallback exists it goes on and says so once, on stderr (:func:`fallback_note`);
where none exists it refuses, exit 2 (:func:`missing`).

================  =====================  ==============================================================
extra             library                without it
================  =====================  ==============================================================
``fast``          numba                  the batch engine runs on numpy (the same runs, slower)
``logs``          pyarrow                CSV logs go through the line reader; Parquet is refused
``dask``          distributed            sweeps run in the calling process; ``--scheduler`` is refused
``plot``          matplotlib             ``--plot`` is refused
================  =====================  ==============================================================
"""

from __future__ import annotations

import sys
from functools import cache
from importlib.util import find_spec
from typing import Literal

from mitlnav.errors import MitlError

__all__ = ["Extra", "installed", "require", "missing", "fallback_note"]

Extra = Literal["fast", "logs", "dask", "plot"]

#: Each extra's library (the module whose presence says the extra is installed).
LIBRARY: dict[Extra, str] = {"fast": "numba", "logs": "pyarrow", "dask": "distributed", "plot": "matplotlib"}

#: What each extra adds where a fallback exists, as the fallback note says it.
_GAIN: dict[str, tuple[str, str]] = {
    "fast": (
        "numba is not installed: the batch engine runs on numpy (the same runs, about 3× slower)",
        "the compiled kernel",
    ),
    "logs": (
        "pyarrow is not installed: the log is read by the line reader (the same result, slower on large logs)",
        "Arrow's CSV reader and Parquet",
    ),
    "dask": (
        "dask is not installed: the sweep runs in this process, on one core",
        "worker processes and clusters",
    ),
}

_noted: set[Extra] = set()


@cache
def installed(extra: Extra) -> bool:
    """True when ``extra``'s library can be imported (found on the path; nothing is imported)."""
    try:
        return find_spec(LIBRARY[extra]) is not None
    except (ImportError, ValueError):  # a broken or half-installed package
        return False


def missing(extra: Extra, what: str) -> MitlError:
    """The error for ``what`` (an option, a file kind) that needs ``extra`` and has no fallback."""
    return MitlError(f"{what} needs {LIBRARY[extra]}, which is not installed: install 'mitlnav[{extra}]'")


def require(extra: Extra, what: str) -> None:
    """Raise :func:`missing` unless ``extra`` is installed."""
    if not installed(extra):
        raise missing(extra, what)


def fallback_note(extra: Extra) -> None:
    """Say once per process, on stderr, that ``extra`` is missing and what the command does instead."""
    if installed(extra) or extra in _noted:
        return
    _noted.add(extra)
    instead, gain = _GAIN[extra]  # only the extras with a fallback are asked about
    print(f"note: {instead}; install 'mitlnav[{extra}]' for {gain}", file=sys.stderr)


def __dir__() -> list[str]:
    """Only what the module exports (its ``__all__``), not the names it uses."""
    return list(__all__)
