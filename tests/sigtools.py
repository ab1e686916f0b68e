"""Test helpers over :class:`mitlnav.check.signals.Signal` that the package itself does not need."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mitlnav.check.signals import Signal, _lin


def values(sig: Signal, s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sig.at`` for many times inside the domain, vectorised (the value at a breakpoint, else the
    linear interpolation of the segment's one-sided limits)."""
    s = np.asarray(s, dtype=float)
    k = np.searchsorted(sig.t, s, side="right") - 1
    k = np.clip(k, 0, len(sig) - 1)
    on = sig.t[k] == s
    if len(sig) == 1:
        return np.where(on, sig.v[k], np.nan)
    ks = np.minimum(k, len(sig) - 2)
    frac = (s - sig.t[ks]) / (sig.t[ks + 1] - sig.t[ks])
    return np.where(on, sig.v[k], _lin(sig.a[ks], sig.b[ks], frac))
