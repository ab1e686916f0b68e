"""mitlnav: robot navigation under MITL constraints (Mavridis, Vrohidis, Baras, Kyriakopoulos, CDC 2019).

Parse a mission written in Metric Interval Temporal Logic, decompose it with the paper's
equivalences (33) and (35), schedule it into a hybrid automaton of time-dependent vector-field
controllers, simulate it in a sphere world, and check the run against the original formula with
exact dense-time semantics. The public API is in :mod:`mitlnav.api`; :class:`mitlnav.Executor` runs a
plan in a robot's own control loop (docs/robot.md).
"""

from __future__ import annotations

from typing import Any

__all__ = ["__version__", "Executor", "Command"]


def __getattr__(name: str) -> Any:
    """``mitlnav.__version__``: the installed package's version, read from its metadata when asked."""
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("mitlnav")
        except PackageNotFoundError:  # a checkout on the path, not installed
            return "0+unknown"
    if name in ("Executor", "Command"):  # numpy: loaded only when asked for (compile needs none)
        from mitlnav.control import executor

        return getattr(executor, name)
    raise AttributeError(f"module 'mitlnav' has no attribute {name!r}")


def __dir__() -> list[str]:
    return list(__all__)
