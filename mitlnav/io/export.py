"""Exports of a hybrid automaton: text (the paper's τ notation and a mode table), JSON, DOT.

Responsibility: ``HybridAutomaton → str`` in three formats, and ``dict → HybridAutomaton`` for
the JSON schema, which is versioned (``"schema": "mitlnav.plan.automaton", "version": 2``) and
documented in :data:`JSON_SCHEMA_DOC`. The DOT output colours modes as the trajectory plots do
(:mod:`mitlnav.io.palette`), following the paper's Figs. 4–6.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

from mitlnav.errors import MitlError
from mitlnav.io.palette import mode_colour
from mitlnav.plan.automaton import (
    REGION_KINDS,
    Flow,
    Guard,
    HybridAutomaton,
    Invariant,
    Mode,
    ModeKind,
    PointGoal,
    Reset,
)
from mitlnav.plan.bounds import At, tau_text

__all__ = ["to_text", "to_json", "to_dict", "from_dict", "from_json", "to_dot", "JSON_SCHEMA", "JSON_VERSION"]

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
                      "via"?: [float], "share"?: float, "origin"?: Bound, "delta"?: float},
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
            f"{g.describe(numeric=True)} → {t}" + (f" [{r.describe()}]" if r.event else "")
            for t, g, r in h.successors(m.name)
        ]
        rows.append(
            (m.name, m.flow.describe(numeric=True), m.invariant.describe(numeric=True), "; ".join(edges))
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
    """The optional flow keys of a guided mode (a leg's via-point and share, a δ override)."""
    out: dict[str, Any] = {}
    if f.via is not None:
        out.update(via=list(f.via), share=f.share, origin=_bound(f.origin))
    if f.delta is not None:
        out["delta"] = f.delta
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
    order = 0
    for m in h.modes():
        colour = mode_colour(m.name, order)
        if m.kind in REGION_KINDS:
            order += 1
        label = f"{m.name}\\nẋ = {_dot_escape(m.flow.describe())}\\n{_dot_escape(m.invariant.describe())}"
        font = "white" if m.kind in _DARK_KINDS else "black"
        lines.append(
            f'  "{_dot_escape(m.name)}" [label="{label}", fillcolor="{colour}", fontcolor="{font}"];'
        )
    x0 = f"x := {list(h.x0)}" if h.x0 else ""
    lines.append(f'  __start -> "{_dot_escape(h.initial)}" [label="{_dot_escape(x0)}"];')
    for u, v, g, r in h.transitions():
        label = _dot_escape(g.describe()) + (f"\\n{_dot_escape(r.describe())}" if r.event else "")
        style = ', style=dashed, color="#d62728"' if g.kind == "violation" else ""
        lines.append(f'  "{_dot_escape(u)}" -> "{_dot_escape(v)}" [label="{label}"{style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"
