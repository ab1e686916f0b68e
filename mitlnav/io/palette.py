"""Mode colours shared by the DOT export and the plots (paper Figs. 4–6 colour each mode's trajectory).

Responsibility: one table from the modes of an automaton, in order, to colours, so that a mode has
the same colour in the automaton drawing and in the trajectory plots, and no two modes share one:
every reach, wait or leave mode takes the next hue, its task the same hue darkened, a guided
reach's legs (``reach:A@k``) their reach's hue; ``done`` is grey and ``violated`` red.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["MODE_COLOURS", "mode_colour", "mode_colours", "text_colour"]

# Sixteen hues, none of them the grey of done or the red of violated (tab10, then tab20b/c's darks).
_SEQUENCE = (
    "#1f77b4",
    "#2ca02c",
    "#9467bd",
    "#ff7f0e",
    "#17becf",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#393b79",
    "#637939",
    "#8c6d31",
    "#7b4173",
    "#3182bd",
    "#e6550d",
    "#31a354",
    "#756bb1",
)
MODE_COLOURS = {"done": "#7f7f7f", "violated": "#d62728", "": "#000000"}


def mode_colour(name: str, hue: int = 0) -> str:
    """Colour of mode ``name`` drawn with hue number ``hue`` (a task's is the hue darkened)."""
    if name in MODE_COLOURS:
        return MODE_COLOURS[name]
    base = _SEQUENCE[hue % len(_SEQUENCE)]
    if hue >= len(_SEQUENCE):  # a second round of hues: lighter, still distinct from the first
        base = _lighten(base)
    return _darken(base) if name.startswith("task") else base


def mode_colours(names: Iterable[str]) -> dict[str, str]:
    """Every mode's colour, for the modes of an automaton in order (:meth:`HybridAutomaton.modes`)."""
    out: dict[str, str] = {}
    hue = 0
    region_hue: dict[str, int] = {}  # the hue of the last reach of each region, for its task
    for name in names:
        if name in MODE_COLOURS:
            out[name] = MODE_COLOURS[name]
            continue
        kind, _, rest = name.partition(":")
        region = rest.split("@")[0].split("#")[0]
        if kind == "task" and region in region_hue:
            out[name] = mode_colour(name, region_hue[region])
            continue
        stem = name.split("@")[0]
        if "@" in name and stem in out:  # a guided reach's leg: its reach's colour
            out[name] = out[stem]
            continue
        if "@" in name:  # legs come before their reach (reach:A@1 … reach:A): the reach takes this hue
            out[stem] = mode_colour(stem, hue)
            out[name] = out[stem]
        else:
            out[name] = mode_colour(name, hue)
        if kind == "reach":
            region_hue[region] = hue
        hue += 1
    return out


def text_colour(background: str) -> str:
    """Black or white, whichever reads better on ``background`` (``#rrggbb``)."""
    r, g, b = (int(background[i : i + 2], 16) / 255 for i in (1, 3, 5))
    return "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"


def _darken(hex_colour: str, factor: float = 0.65) -> str:
    r, g, b = (int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))
    return "#{:02x}{:02x}{:02x}".format(*(int(c * factor) for c in (r, g, b)))


def _lighten(hex_colour: str, amount: float = 0.45) -> str:
    r, g, b = (int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))
    return "#{:02x}{:02x}{:02x}".format(*(int(c + (255 - c) * amount) for c in (r, g, b)))
