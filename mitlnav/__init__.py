"""mitlnav: robot navigation under MITL constraints (Mavridis, Vrohidis, Baras, Kyriakopoulos, CDC 2019).

Parse a mission written in Metric Interval Temporal Logic, decompose it with the paper's
equivalences (33) and (35), schedule it into a hybrid automaton of time-dependent vector-field
controllers, simulate it in a sphere world, and check the run against the original formula with
exact dense-time semantics. The public API is in :mod:`mitlnav.api`.
"""

from __future__ import annotations

__version__ = "0.1.0"
