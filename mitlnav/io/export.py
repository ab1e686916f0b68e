"""Exports of a hybrid automaton: text (the paper's τ notation and a mode table), JSON, DOT.

Responsibility: ``HybridAutomaton → str`` in the formats of :data:`FORMATS` (keyed by name, as
``mitlnav compile --format`` takes them), the text of a mode's flow, invariant, guards and resets
that they share (:func:`flow_text`, …; the automaton itself holds data only), and
``dict → HybridAutomaton`` for the JSON schema, which is versioned (``"schema": "mitlnav.plan.automaton", "version": 2``) and
documented in :data:`JSON_SCHEMA_DOC`. The DOT output colours modes as the trajectory plots do
(:mod:`mitlnav.io.palette`), following the paper's Figs. 4–6.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from mitlnav.errors import MitlError
from mitlnav.io.palette import mode_colours, text_colour
from mitlnav.plan.automaton import (
    Flow,
    Guard,
    HybridAutomaton,
    Invariant,
    Mode,
    ModeKind,
    PointGoal,
    Reset,
    compact_names,
    point_text,
)
from mitlnav.plan.bounds import At, tau_text

__all__ = [
    "FORMATS",
    "Format",
    "render",
    "to_text",
    "to_json",
    "to_dict",
    "from_dict",
    "from_json",
    "to_dot",
    "flow_text",
    "invariant_text",
    "guard_text",
    "reset_text",
    "JSON_SCHEMA",
    "JSON_VERSION",
]

JSON_SCHEMA = "mitlnav.plan.automaton"
JSON_VERSION = 2

#: Modes drawn on a dark fill in DOT (white text).
_DARK_KINDS: tuple[ModeKind, ...] = ("reach", "leg", "task", "violated")

JSON_SCHEMA_DOC = """\
{
  "schema": "mitlnav.plan.automaton", "version": 2,   # version 1 (no point goals) is read too
  "initial": str,                      # q0
  "dimension": int | null,             # n of X = R^n (null without a world)
  "x0": [float] | null,
  "decomposition": str,                # symbolic, paper's tau notation
  "decomposition_numeric": str,
  "events": {tau: str},                # tau name -> when it happens
  "modes": [{"name", "kind": reach|leg|task|wait|leave|done|violated, "region",
             "flow": {"attract", "deadline": Bound|null, "task", "avoid": [str], "point": Point|null,
                      # only on guided modes (docs/guidance.md):
                      "via"?: [float], "share"?: float, "origin"?: Bound, "delta"?: float,
                      "guide"?: float},   # a reach routed when flown: the route's clearance s
             "invariant": {"until": Bound|null, "free_of": [str], "until_text"?: str},
             "start": Bound|null, "end": Bound|null}],
  "edges": [{"source", "target",
             "guard": {"kind": enter|elapsed|violation|arrive, "region", "time": Bound|null,
                       "not_before": [Bound], "sets": [str], "goal": Point|null,
                       "point"?: [float], "radius"?: float, "time_text"?: str},   # legs only
             "reset": {"event": str|null}}]
}
Bound = {"offset": float | "inf", "event": str | null, "text": str | null}   # event + offset
Point = {"label": str, "center": [float] | null, "radius": float}         # a goal ball, not a region
"""


# -- the parts: a mode's flow and invariant, a transition's guard and reset ---------------------
def flow_text(f: Flow, numeric: bool = False) -> str:
    """``u_γ(A, by τ1+3) + u_ψ(A) + u_β(B, O1..O4)`` (eqs. 15, 29–32, 34, 36); ``0`` when the mode holds still."""
    terms = []
    target = f.attract or (f.point.label if f.point is not None else None)
    if f.via is not None:
        terms.append(f"u_γ({point_text(f.via)}, by {f.by_text(numeric)})")
    elif target:
        by = f.deadline.numeric() if (numeric and f.deadline) else str(f.deadline)
        terms.append(f"u_γ({target}, by {by})")
    if f.task:
        terms.append(f"u_ψ({f.task})")
    if f.avoid:
        terms.append(f"u_β({compact_names(f.avoid)})")
    return " + ".join(terms) if terms else "0"


def invariant_text(inv: Invariant, numeric: bool = False) -> str:
    """``t ≤ 10, x ∉ B, O1..O4``; ``true`` when nothing is required."""
    parts = []
    if inv.until_text is not None:
        parts.append(f"t ≤ {inv.until_text}")
    elif inv.until is not None and not inv.until.is_infinite:
        parts.append(f"t ≤ {inv.until.numeric() if numeric else inv.until}")
    if inv.free_of:
        parts.append(f"x ∉ {compact_names(inv.free_of)}")
    return ", ".join(parts) if parts else "true"


def guard_text(g: Guard, numeric: bool = False) -> str:
    """The guard's condition: ``x ∈ A, t ≥ 5``, ``t ≥ τ1+3``, ``t > 10 or x ∈ B`` or ``‖x − (6.27, 5.18)‖ ≤ 0.5``."""

    def b(x: At) -> str:
        return x.numeric() if numeric else str(x)

    if g.kind == "arrive":
        assert g.point is not None
        return f"‖x − {point_text(g.point)}‖ ≤ {g.radius:.3g}"
    if g.kind == "enter":
        rel = [x for x in g.not_before if x.offset > 0 or x.event]
        where = g.region if g.region is not None else (g.goal.label if g.goal else "?")
        return f"x ∈ {where}" + "".join(f", t ≥ {b(x)}" for x in rel)
    if g.kind == "elapsed":
        assert g.time is not None
        return f"t ≥ {b(g.time)}"
    parts = []
    if g.time_text is not None:
        parts.append(f"t > {g.time_text}")
    elif g.time is not None:
        parts.append(f"t > {b(g.time)}")
    if g.sets:
        parts.append(f"x ∈ {compact_names(g.sets)}")
    return " or ".join(parts) if parts else "false"


def reset_text(r: Reset) -> str:
    """``τ1 := t``; empty when the transition sets no event clock."""
    return f"{tau_text(r.event)} := t" if r.event else ""


# -- text ------------------------------------------------------------------------------------
def to_text(h: HybridAutomaton, *, title: str | None = None) -> str:
    """The decomposition in τ notation, the events, and a mode table (what ``mitlnav compile`` prints)."""
    lines: list[str] = []
    if title:
        lines += [title, ""]
    lines.append("decomposition (eqs. 33, 35; sufficient for the formula):")
    lines.append(f"  {h.decomposition}")
    if h.decomposition_numeric != h.decomposition:
        lines.append(f"  = {h.decomposition_numeric}")
    if h.event_windows:
        lines.append("events (Remark 4):")
        for tau, text in h.event_windows.items():
            lines.append(f"  {tau_text(tau)} = {text}")
    lines.append("")
    lines.append(
        f"hybrid automaton (Def. 4): X = {h.X}, q0 = {h.q0}" + (f", x0 = {list(h.x0)}" if h.x0 else "")
    )
    rows = [("mode", "flow ẋ =", "invariant", "transitions")]
    for m in h.modes():
        edges = [
            f"{guard_text(g, numeric=True)} → {t}" + (f" [{reset_text(r)}]" if r.event else "")
            for t, g, r in h.successors(m.name)
        ]
        rows.append(
            (
                m.name,
                flow_text(m.flow, numeric=True),
                invariant_text(m.invariant, numeric=True),
                "; ".join(edges),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    for i, r in enumerate(rows):
        lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(r[:3], widths, strict=True)) + "  " + r[3])
        if i == 0:
            lines.append("  " + "  ".join("-" * w for w in widths) + "  " + "-" * 11)
    return "\n".join(lines) + "\n"


# -- JSON ------------------------------------------------------------------------------------
def _bound(b: At | None) -> dict[str, Any] | None:
    if b is None:
        return None
    return {"offset": "inf" if math.isinf(b.offset) else float(b.offset), "event": b.event, "text": b.text}


def _unbound(d: Mapping[str, Any] | None) -> At | None:
    if d is None:
        return None
    off = math.inf if d["offset"] == "inf" else float(d["offset"])
    return At(off, d.get("event"), d.get("text"))


def _guided_flow(f: Flow) -> dict[str, Any]:
    """The optional flow keys of a guided mode (a leg's via-point and share, a δ override, the route's
    clearance of a reach routed when it is flown)."""
    out: dict[str, Any] = {}
    if f.via is not None:
        out.update(via=list(f.via), share=f.share, origin=_bound(f.origin))
    if f.delta is not None:
        out["delta"] = f.delta
    if f.guide is not None:  # a reach routed when flown: the route's clearance (docs/guidance.md)
        out["guide"] = f.guide
    return out


def _point(p: PointGoal | None) -> dict[str, Any] | None:
    if p is None:
        return None
    return {"label": p.label, "center": list(p.center) if p.center is not None else None, "radius": p.radius}


def _unpoint(d: Mapping[str, Any] | None) -> PointGoal | None:
    if d is None:
        return None
    centre = d["center"]
    return PointGoal(
        str(d["label"]), tuple(float(c) for c in centre) if centre is not None else None, float(d["radius"])
    )


def to_dict(h: HybridAutomaton) -> dict[str, Any]:
    """The automaton as plain data (schema :data:`JSON_SCHEMA_DOC`)."""
    modes = []
    for m in h.modes():
        modes.append(
            {
                "name": m.name,
                "kind": m.kind,
                "region": m.region,
                "flow": {
                    "attract": m.flow.attract,
                    "deadline": _bound(m.flow.deadline),
                    "task": m.flow.task,
                    "avoid": list(m.flow.avoid),
                    "point": _point(m.flow.point),
                    **_guided_flow(m.flow),
                },
                "invariant": {
                    "until": _bound(m.invariant.until),
                    "free_of": list(m.invariant.free_of),
                    **({"until_text": m.invariant.until_text} if m.invariant.until_text is not None else {}),
                },
                "start": _bound(m.start),
                "end": _bound(m.end),
            }
        )
    edges = [
        {
            "source": u,
            "target": v,
            "guard": {
                "kind": g.kind,
                "region": g.region,
                "time": _bound(g.time),
                "not_before": [_bound(b) for b in g.not_before],
                "sets": list(g.sets),
                "goal": _point(g.goal),
                **({"point": list(g.point), "radius": g.radius} if g.point is not None else {}),
                **({"time_text": g.time_text} if g.time_text is not None else {}),
            },
            "reset": {"event": r.event},
        }
        for u, v, g, r in h.transitions()
    ]
    return {
        "schema": JSON_SCHEMA,
        "version": JSON_VERSION,
        "initial": h.initial,
        "dimension": h.dimension,
        "x0": list(h.start) if h.start else None,
        "decomposition": h.decomposition,
        "decomposition_numeric": h.decomposition_numeric,
        "events": dict(h.event_windows),
        "modes": modes,
        "edges": edges,
    }


def to_json(h: HybridAutomaton, *, indent: int | None = 2) -> str:
    """The automaton as JSON text; :func:`from_json` loads it back."""
    return json.dumps(to_dict(h), indent=indent, ensure_ascii=False)


def from_dict(data: Mapping[str, Any]) -> HybridAutomaton:
    """Load an automaton from :func:`to_dict` data; raises :class:`MitlError` on a wrong schema/version."""
    if data.get("schema") != JSON_SCHEMA:
        raise MitlError(f"not a mitlnav automaton (schema {data.get('schema')!r}, expected {JSON_SCHEMA!r})")
    if data.get("version") not in (1, JSON_VERSION):
        raise MitlError(
            f"unsupported automaton version {data.get('version')!r} (this mitlnav reads {JSON_VERSION})"
        )
    try:
        modes: list[Mode] = []
        edges: list[tuple[str, str, Guard, Reset]] = []
        for m in data["modes"]:
            f, inv = m["flow"], m["invariant"]
            mode = Mode(
                m["name"],
                m["kind"],
                Flow(
                    f["attract"],
                    _unbound(f["deadline"]),
                    f["task"],
                    tuple(f["avoid"]),
                    tuple(float(v) for v in f["via"]) if f.get("via") is not None else None,
                    float(f.get("share", 1.0)),
                    _unbound(f.get("origin")),
                    float(f["delta"]) if f.get("delta") is not None else None,
                    _unpoint(f.get("point")),
                    float(f["guide"]) if f.get("guide") is not None else None,
                ),
                Invariant(_unbound(inv["until"]), tuple(inv["free_of"]), inv.get("until_text")),
                m["region"],
                _unbound(m["start"]),
                _unbound(m["end"]),
            )
            modes.append(mode)
        for e in data["edges"]:
            gd = e["guard"]
            guard = Guard(
                gd["kind"],
                gd["region"],
                _unbound(gd["time"]),
                tuple(b for b in (_unbound(x) for x in gd["not_before"]) if b is not None),
                tuple(gd["sets"]),
                tuple(float(v) for v in gd["point"]) if gd.get("point") is not None else None,
                float(gd.get("radius", 0.0)),
                gd.get("time_text"),
                _unpoint(gd.get("goal")),
            )
            edges.append((str(e["source"]), str(e["target"]), guard, Reset(e["reset"]["event"])))
        h = HybridAutomaton(
            tuple(modes),
            tuple(edges),
            data["initial"],
            data["dimension"],
            tuple(data["x0"]) if data["x0"] is not None else None,
            data["decomposition"],
            data["decomposition_numeric"],
            dict(data["events"]),
        )
    except (KeyError, TypeError, ValueError) as e:
        raise MitlError(f"malformed automaton JSON: {type(e).__name__}: {e}") from None
    h.validate()
    return h


def from_json(text: str) -> HybridAutomaton:
    """Inverse of :func:`to_json`."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise MitlError(
            f"automaton JSON does not parse: line {e.lineno}, column {e.colno}: {e.msg}"
        ) from None
    return from_dict(data)


# -- DOT -------------------------------------------------------------------------------------
def _dot_escape(s: str) -> str:
    return s.replace("\\", "\\\\").replace('"', '\\"')


def to_dot(h: HybridAutomaton, *, name: str = "mitlnav") -> str:
    """Graphviz DOT text: one box per mode (flow and invariant), one arrow per transition (guard / reset)."""
    lines = [
        f'digraph "{_dot_escape(name)}" {{',
        "  rankdir=LR;",
        '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=11];',
        '  edge [fontname="Helvetica", fontsize=10];',
        '  __start [shape=point, width=0.1, label=""];',
    ]
    colours = mode_colours(m.name for m in h.modes())
    for m in h.modes():
        colour = colours[m.name]
        label = (
            f"{m.name}\\nẋ = {_dot_escape(flow_text(m.flow))}\\n{_dot_escape(invariant_text(m.invariant))}"
        )
        font = text_colour(colour)
        lines.append(
            f'  "{_dot_escape(m.name)}" [label="{label}", fillcolor="{colour}", fontcolor="{font}"];'
        )
    x0 = f"x := {list(h.x0)}" if h.x0 else ""
    lines.append(f'  __start -> "{_dot_escape(h.initial)}" [label="{_dot_escape(x0)}"];')
    for u, v, g, r in h.transitions():
        label = _dot_escape(guard_text(g)) + (f"\\n{_dot_escape(reset_text(r))}" if r.event else "")
        style = ', style=dashed, color="#d62728"' if g.kind == "violation" else ""
        lines.append(f'  "{_dot_escape(u)}" -> "{_dot_escape(v)}" [label="{label}"{style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


# -- the registry ------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Format:
    """An output format of the automaton: its name, what it is, and ``render(h, title, name) → text``.

    ``title`` heads the text format (the other formats leave it to the caller, on stderr); ``name``
    names the DOT graph.
    """

    name: str
    summary: str
    render: Callable[[HybridAutomaton, str | None, str], str]


def _text_format(h: HybridAutomaton, title: str | None, name: str) -> str:
    return to_text(h, title=title)


def _json_format(h: HybridAutomaton, title: str | None, name: str) -> str:
    return to_json(h) + "\n"


def _dot_format(h: HybridAutomaton, title: str | None, name: str) -> str:
    return to_dot(h, name=name)


#: The formats by name, in the order ``mitlnav compile --format`` lists them.
FORMATS: Mapping[str, Format] = {
    f.name: f
    for f in (
        Format("text", "the decomposition in τ notation, the events and the mode table", _text_format),
        Format("json", f"the automaton as JSON (schema {JSON_SCHEMA}, version {JSON_VERSION})", _json_format),
        Format("dot", "Graphviz DOT, modes coloured as the trajectory plots", _dot_format),
    )
}


def render(fmt: str, h: HybridAutomaton, *, title: str | None = None, name: str = "mitlnav") -> str:
    """The automaton in format ``fmt`` (a key of :data:`FORMATS`)."""
    try:
        f = FORMATS[fmt]
    except KeyError:
        raise MitlError(f"unknown automaton format {fmt!r} (known: {', '.join(FORMATS)})") from None
    return f.render(h, title, name)
