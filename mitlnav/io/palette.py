"""Mode colours shared by the DOT export and the plots (paper Figs. 4–6 colour each mode's trajectory).

Responsibility: one table from mode kind (and visit order) to a colour, so that a mode has the
same colour in the automaton drawing and in the trajectory plots.
"""

from __future__ import annotations

__all__ = ["MODE_COLOURS", "mode_colour"]

# One hue per reach/task pair, in the order the modes are visited; done grey, violated red.
_SEQUENCE = ("#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#bcbd22")
MODE_COLOURS = {"done": "#7f7f7f", "violated": "#d62728", "": "#000000"}
# wait modes (holding still until an avoid window closes) and leave modes (out to a standoff point)
_PREFIX_COLOURS = {"wait": "#c5b0d5", "leave": "#f7b6d2"}


def mode_colour(name: str, order: int = 0) -> str:
    """Colour of mode ``name``; ``order`` is its position among the reach/task modes (0-based)."""
    if name in MODE_COLOURS:
        return MODE_COLOURS[name]
    kind = name.split(":", 1)[0]
    if kind in _PREFIX_COLOURS:
        return _PREFIX_COLOURS[kind]
    base = _SEQUENCE[(order // 2) % len(_SEQUENCE)] if name.startswith(("reach", "task")) else "#000000"
    if name.startswith("task"):
        return _darken(base)
    return base


def _darken(hex_colour: str, factor: float = 0.65) -> str:
    r, g, b = (int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))
    return "#{:02x}{:02x}{:02x}".format(*(int(c * factor) for c in (r, g, b)))
