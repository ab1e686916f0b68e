"""The hybrid automaton of a schedule (paper Definition 4; Figs. 2–4).

Responsibility: ``Schedule (+ World) → HybridAutomaton``, a frozen value holding its modes and
transitions as plain tuples, with the eleven-tuple ``H = (Q, X, E, U, f, δ, Inv, guard, ρ, q0, x0)``
visible as properties. The ``networkx.DiGraph`` view (``.graph``) is built on first access only, so
that compiling a spec does not pay networkx's import. Modes carry *data*
describing their controller terms (u_γ goal and deadline, u_β sets avoided, task), not callables:
the controllers' parameters (eqs. 7–9) are computed by the simulator at each switch, from the
time left, as the paper's values arise (docs/paper.md §5, docs/numerics.md §4). How a mode, a
guard or a reset reads as text is :mod:`mitlnav.io.export`'s business (its format registry); this
module keeps only the decomposition's τ-notation strings, which the automaton's JSON schema carries.

Graph schema of ``.graph`` (the structure is checked by :meth:`HybridAutomaton.validate`):

* node ``name`` with attribute ``mode`` (:class:`Mode`);
* edge ``(q, q′)`` with attributes ``guard`` (:class:`Guard`) and ``reset`` (:class:`Reset`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import TYPE_CHECKING, Any, Literal, get_args

from mitlnav.errors import MitlError, ScheduleError
from mitlnav.frozen import FrozenDict
from mitlnav.labels import LabelKind
from mitlnav.plan.bounds import At, tau_text
from mitlnav.plan.decompose import Visit
from mitlnav.plan.schedule import Schedule
from mitlnav.plan.travel import leave_time, standoff
from mitlnav.world.model import Ball, World

if TYPE_CHECKING:  # networkx loads only when ``.graph`` is asked for
    import networkx as nx

__all__ = [
    "PointGoal",
    "ModeKind",
    "GuardKind",
    "TERMINAL_KINDS",
    "REGION_KINDS",
    "Flow",
    "Invariant",
    "Guard",
    "Reset",
    "Mode",
    "Transition",
    "HybridAutomaton",
    "build",
    "with_legs",
    "point_text",
    "compact_names",
    "AutomatonError",
]


class AutomatonError(MitlError):
    """An automaton that breaks the graph schema (raised by ``validate``)."""


ModeKind = Literal[LabelKind, "leg"]
"""The kinds of a mode: its label's (:data:`~mitlnav.labels.LabelKind`) and ``leg``. reach: u_γ to a region; leg: u_γ to a via-point of a guided reach; task: the region's u_ψ; wait:
hold still outside every set avoided until a window closes; leave: u_γ to a standoff point out of a
region that is avoided next; done/violated."""

GuardKind = Literal["enter", "elapsed", "violation", "arrive"]
"""The kinds of :class:`Guard`."""

#: The modes that end the run (no outgoing edges).
TERMINAL_KINDS: tuple[ModeKind, ...] = ("done", "violated")
#: The modes about their region's ball: u_γ reaches it (reach) or u_ψ runs in it (task); the robot ends there.
REGION_KINDS: tuple[ModeKind, ...] = ("reach", "task")


@dataclass(frozen=True, slots=True)
class PointGoal:
    """A goal ball that is not a named region: a standoff point (leave modes) or a via point.

    u_γ (eq. 15) drives to ``center`` and the guard fires inside ``radius`` (times ``1 − margin``),
    exactly as for a region. ``center`` is ``None`` when the plan was built without a world (the
    point is then only described, never flown).
    """

    label: str
    center: tuple[float, ...] | None
    radius: float

    def ball(self) -> Ball:
        """The goal as a :class:`~mitlnav.world.model.Ball` (needs the centre)."""
        if self.center is None:
            raise ValueError(f"the point goal {self.label} has no centre: plan with a world")
        return Ball(self.center, self.radius)


@dataclass(frozen=True, slots=True)
class Flow:
    """The vector field of a mode, ``ẋ = u_γ + u_ψ + Σ u_β`` (eqs. 15, 29–32, 34, 36; CDC Fig. 3).

    ``attract`` is the region u_γ drives to by ``deadline``, or ``point`` a goal ball that is not a
    region (same u_γ); ``task`` the region whose task u_ψ runs; ``avoid`` the sets u_β keeps the robot
    out of, with x_d the mode's goal or task centre. All empty means ``ẋ = 0`` (hold still).
    A *leg* of a guided approach (``via`` set) attracts to the point ``via`` instead of a region,
    by ``origin + share·(deadline − origin)``: its share of the approach's time budget, from the
    approach's start ``origin`` to the region's ``deadline``, in proportion to the route length
    (docs/guidance.md). ``delta`` overrides the δ of eq. (29) for u_β (guided approaches keep the
    shells off the route). ``guide`` is set on a reach that is routed when it is flown: the route's
    clearance s (docs/guidance.md); the engines run the slide predictor from the robot's actual
    state on entry and route the reach through via-points when it would be trapped.
    """

    attract: str | None = None
    deadline: At | None = None
    task: str | None = None
    avoid: tuple[str, ...] = ()
    via: tuple[float, ...] | None = None
    share: float = 1.0
    origin: At | None = None
    delta: float | None = None
    point: PointGoal | None = None
    guide: float | None = None

    @property
    def goal(self) -> str | None:
        """The x_d of the mode's u_β terms (a region; a leg's x_d is ``via``)."""
        return self.attract or self.task

    def leg_deadline(self, events: Mapping[str, float]) -> float:
        """A leg's deadline ``origin + share·(deadline − origin)`` for the realised τ's."""
        assert self.deadline is not None
        end = self.deadline.resolve(events)
        if self.origin is None or self.share >= 1.0:
            return end
        o = self.origin.resolve(events)
        return o + self.share * (end - o)

    def by_text(self, numeric: bool = False) -> str:
        """The deadline as text: the region's bound, or a leg's share of the approach's budget."""
        if self.deadline is None:
            return "∞"
        if self.via is None or self.origin is None or self.share >= 1.0:
            return self.deadline.numeric() if numeric else str(self.deadline)
        o, d = self.origin, self.deadline
        if o.event == d.event:  # the same clock: one bound
            value = f"{o.offset + self.share * (d.offset - o.offset):.4g}"
            return value if o.event is None else f"{tau_text(o.event)}+{value}"
        ot, dt = (o.numeric(), d.numeric()) if numeric else (str(o), str(d))
        return f"{ot} + {self.share:.3g}·({dt} − {ot})"


@dataclass(frozen=True, slots=True)
class Invariant:
    """Inv(q): ``t ≤ until`` (when set), x outside every set in ``free_of``, x inside the workspace.

    ``until_text`` replaces ``until`` for a leg, whose deadline is a share of its approach's budget."""

    until: At | None = None
    free_of: tuple[str, ...] = ()
    until_text: str | None = None


@dataclass(frozen=True, slots=True)
class Guard:
    """guard(q, q′): the condition that enables the transition.

    kinds: ``"enter"`` (‖x − c‖ ≤ r(1 − margin) and t ≥ every bound in ``not_before``; Fig. 2;
    the ball is ``region``'s or the point goal ``goal``'s), ``"elapsed"`` (t ≥ ``time``: the task's
    clock reached its duration, or a wait ended), ``"violation"`` (the deadline ``time`` expired, or
    x entered one of ``sets`` or left the workspace), ``"arrive"`` (a leg's via-point:
    ‖x − ``point``‖ ≤ ``radius``).
    """

    kind: GuardKind
    region: str | None = None
    time: At | None = None
    not_before: tuple[At, ...] = ()
    sets: tuple[str, ...] = ()
    point: tuple[float, ...] | None = None
    radius: float = 0.0
    time_text: str | None = None
    goal: PointGoal | None = None


@dataclass(frozen=True, slots=True)
class Reset:
    """ρ(q, q′, x, e): the continuous state is kept (x′ = x); the event clock ``τ_event := t`` is set."""

    event: str | None = None


@dataclass(frozen=True, slots=True)
class Mode:
    """A discrete state q ∈ Q: its kind (:data:`ModeKind`), flow and invariant.

    ``region`` is the region the mode is about (reached, tasked, waited for, or left). A ``leg`` is
    one piece of a guided reach of ``region`` (``reach:A@1``, ``reach:A@2``, …, then ``reach:A``):
    u_γ to a via-point with its share of the deadline (docs/guidance.md).
    """

    name: str
    kind: ModeKind
    flow: Flow
    invariant: Invariant
    region: str | None = None
    start: At | None = None
    end: At | None = None


#: One transition ``(q, q′, guard, reset)``.
Transition = tuple[str, str, Guard, Reset]


@dataclass(frozen=True)
class HybridAutomaton:
    """``H = (Q, X, E, U, f, δ, Inv, guard, ρ, q0, x0)`` (Definition 4).

    ``mode_table`` lists the modes in execution order, ``transition_table`` the transitions
    (grouped by source, in mode order). ``decomposition`` and ``decomposition_numeric`` are the
    conjunction the automaton implements, in the paper's τ notation (symbolic bounds and numbers).
    ``balls`` are the world's sets when the automaton was built with a world (``validate`` then
    also checks the geometry of mode switches).
    """

    mode_table: tuple[Mode, ...]
    transition_table: tuple[Transition, ...]
    initial: str
    dimension: int | None = None
    start: tuple[float, ...] | None = None
    decomposition: str = ""
    decomposition_numeric: str = ""
    event_windows: Mapping[str, str] = field(default_factory=dict)
    balls: Mapping[str, Ball] = field(default_factory=dict, compare=False)  # world geometry, not in JSON
    by_name: Mapping[str, Mode] = field(init=False, repr=False, compare=False)
    out_edges: Mapping[str, tuple[tuple[str, Guard, Reset], ...]] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        order = {m.name: i for i, m in enumerate(self.mode_table) if isinstance(m, Mode)}
        grouped = sorted(self.transition_table, key=lambda e: order.get(e[0], len(order)))
        object.__setattr__(self, "transition_table", tuple(grouped))
        object.__setattr__(self, "event_windows", FrozenDict(self.event_windows))
        object.__setattr__(self, "balls", FrozenDict(self.balls))
        object.__setattr__(
            self, "by_name", FrozenDict({m.name: m for m in self.mode_table if isinstance(m, Mode)})
        )
        out: dict[str, list[tuple[str, Guard, Reset]]] = {}
        for u, v, g, r in self.transition_table:
            out.setdefault(u, []).append((v, g, r))
        object.__setattr__(self, "out_edges", FrozenDict({u: tuple(es) for u, es in out.items()}))

    @classmethod
    def from_graph(cls, graph: nx.DiGraph[str], initial: str, **rest: Any) -> HybridAutomaton:
        """An automaton from a graph of the schema above (the inverse of ``.graph``)."""
        modes = tuple(d.get("mode") for _, d in graph.nodes(data=True))
        edges = tuple((str(u), str(v), d.get("guard"), d.get("reset")) for u, v, d in graph.edges(data=True))
        return cls(modes, edges, initial, **rest)  # type: ignore[arg-type]  # validate() checks the data

    @cached_property
    def graph(self) -> nx.DiGraph[str]:
        """The automaton as a frozen ``networkx.DiGraph``, built once on first access (copy it to change it)."""
        import networkx as nx

        g: nx.DiGraph[str] = nx.DiGraph()
        for m in self.mode_table:
            g.add_node(m.name, mode=m)
        for u, v, gd, r in self.transition_table:
            g.add_edge(u, v, guard=gd, reset=r)
        frozen: nx.DiGraph[str] = nx.freeze(g)
        return frozen

    # -- the eleven-tuple --------------------------------------------------------------------
    @property
    def Q(self) -> tuple[str, ...]:  # noqa: N802 - the paper's symbol
        """Modes, in execution order."""
        return tuple(m.name for m in self.mode_table)

    @property
    def X(self) -> str:  # noqa: N802
        """The continuous state space ℝⁿ."""
        return f"R^{self.dimension}" if self.dimension else "R^n"

    @property
    def E(self) -> tuple[str, ...]:  # noqa: N802
        """Events: the entry events τᵢ, then the clock and violation events."""
        events = [r.event for *_, r in self.transition_table if r.event]
        return tuple(events) + ("elapsed", "violation")

    @property
    def U(self) -> str:  # noqa: N802
        """Admissible controls (unbounded, as in the paper)."""
        return self.X

    def f(self, q: str) -> Flow:
        """The vector field of mode q."""
        return self.mode(q).flow

    def delta(self, q: str, event: str) -> str:
        """The discrete transition function δ(q, e) (event: an edge's guard kind or its τ)."""
        for target, g, r in self.successors(q):
            if event in (g.kind, r.event):
                return target
        raise KeyError(f"no transition from {q} on {event}")

    def Inv(self, q: str) -> Invariant:  # noqa: N802
        """The invariant (domain) of mode q."""
        return self.mode(q).invariant

    def _edge(self, q: str, target: str) -> tuple[Guard, Reset]:
        for v, g, r in self.successors(q):
            if v == target:
                return g, r
        raise KeyError(f"no transition {q} → {target}")

    def guard(self, q: str, target: str) -> Guard:
        """guard(q, q′)."""
        return self._edge(q, target)[0]

    def rho(self, q: str, target: str) -> Reset:
        """The reset ρ(q, q′)."""
        return self._edge(q, target)[1]

    @property
    def q0(self) -> str:
        return self.initial

    @property
    def x0(self) -> tuple[float, ...] | None:
        return self.start

    # -- access --------------------------------------------------------------------------------
    def mode(self, q: str) -> Mode:
        return self.by_name[q]

    def modes(self) -> Iterator[Mode]:
        yield from self.mode_table

    def transitions(self) -> Iterator[tuple[str, str, Guard, Reset]]:
        yield from self.transition_table

    def successors(self, q: str) -> list[tuple[str, Guard, Reset]]:
        return list(self.out_edges.get(q, ()))

    def validate(self) -> None:
        """Check the schema and the structure of Figs. 2–4.

        Every mode is a :class:`Mode` of a known kind with a unique name; the initial mode exists;
        every transition joins two modes, once, with a guard and a reset; every reach or leave mode
        has exactly one entry guard and one violation edge (a reach attracts to its region, a leave
        to a point), every task or wait mode one clock edge; every mode but the terminal ones can
        reach ``done``; events are unique. And no mode starts with the robot inside a set it
        avoids: along the chain from q0, each set a mode avoids that its predecessor did not is
        disjoint from where the predecessor leaves the robot (its region, its point goal, or x0),
        by name and, with ``balls``, geometrically.
        """
        names: set[str] = set()
        for m in self.mode_table:
            if not isinstance(m, Mode):
                raise AutomatonError(f"mode {m!r} is not a valid mode")
            if m.name in names:
                raise AutomatonError(f"mode {m.name!r} is listed twice")
            if m.kind not in get_args(ModeKind):
                raise AutomatonError(f"mode {m.name!r} has unknown kind {m.kind!r}")
            names.add(m.name)
        if self.initial not in names:
            raise AutomatonError(f"initial mode {self.initial!r} is not a mode")
        pairs: set[tuple[str, str]] = set()
        for u, v, g, r in self.transition_table:
            if u not in names or v not in names:
                raise AutomatonError(f"edge {u} → {v} joins an unknown mode")
            if not isinstance(g, Guard) or not isinstance(r, Reset):
                raise AutomatonError(f"edge {u} → {v} lacks a guard or a reset")
            if g.kind not in get_args(GuardKind):
                raise AutomatonError(f"edge {u} → {v} has unknown guard kind {g.kind!r}")
            if (u, v) in pairs:
                raise AutomatonError(f"edge {u} → {v} is listed twice")
            pairs.add((u, v))
        events = [r.event for *_, r in self.transition_table if r.event]
        if len(events) != len(set(events)):
            raise AutomatonError(f"events are not unique: {events}")
        if "done" not in names or "violated" not in names:
            raise AutomatonError("the automaton needs a done and a violated mode")
        can_finish = _ancestors(self.transition_table, "done")
        for m in self.modes():
            out = self.successors(m.name)
            kinds = sorted(gd.kind for _, gd, _ in out)
            if m.kind == "reach" or m.kind == "leave":
                if kinds != ["enter", "violation"]:
                    raise AutomatonError(
                        f"{m.kind} mode {m.name} needs one entry and one violation edge, has {kinds}"
                    )
                if m.kind == "reach" and m.flow.attract != m.region:
                    raise AutomatonError(f"reach mode {m.name} does not attract to its region")
                if m.kind == "leave" and m.flow.point is None:
                    raise AutomatonError(f"leave mode {m.name} has no point goal")
            if (m.kind == "task" or m.kind == "wait") and kinds.count("elapsed") != 1:
                raise AutomatonError(f"{m.kind} mode {m.name} needs one clock edge, has {kinds}")
            if m.kind == "leg":
                if kinds != ["arrive", "violation"]:
                    raise AutomatonError(f"leg {m.name} needs one arrive and one violation edge, has {kinds}")
                if m.flow.via is None or m.flow.deadline is None:
                    raise AutomatonError(f"leg {m.name} has no via-point or no deadline")
            if m.kind not in TERMINAL_KINDS and m.name not in can_finish:
                raise AutomatonError(f"mode {m.name} cannot reach done")
            if m.kind in TERMINAL_KINDS and out:
                raise AutomatonError(f"terminal mode {m.name} has outgoing edges")
        self._validate_switches()

    def _validate_switches(self) -> None:
        """No mode starts with the robot inside a set it avoids (see :meth:`validate`)."""
        where: tuple[str, Ball | None, str | None] = (
            "x0",
            Ball(tuple(self.start), 0.0) if self.start is not None else None,
            None,
        )  # (what, ball if known, region name)
        before: frozenset[str] = frozenset()
        q: str | None = self.initial
        seen: set[str] = set()
        while q is not None and q not in seen:
            seen.add(q)
            m = self.mode(q)
            for name in m.invariant.free_of:
                if name in before:
                    continue
                if where[2] == name or (
                    where[1] is not None and name in self.balls and _overlap(where[1], self.balls[name])
                ):
                    raise AutomatonError(
                        f"mode {m.name} avoids {name} but may start with the robot inside it "
                        f"(the robot is where {where[0]} left it)"
                    )
            before = frozenset(m.invariant.free_of)
            if m.kind in REGION_KINDS and m.region is not None:
                where = (m.name, self.balls.get(m.region), m.region)
            elif m.kind == "leave" and m.flow.point is not None:
                pt = m.flow.point
                where = (m.name, pt.ball() if pt.center is not None else None, None)
            elif m.kind == "leg" and m.flow.via is not None:
                where = (m.name, Ball(m.flow.via, 0.0), None)
            nxt = [t for t, gd, _ in self.successors(q) if gd.kind != "violation"]
            q = nxt[0] if nxt else None


def _overlap(a: Ball, b: Ball) -> bool:
    """Whether two closed balls share a point."""
    return math.dist(a.center, b.center) <= a.radius + b.radius


def _ancestors(edges: tuple[Transition, ...], target: str) -> set[str]:
    """Modes from which ``target`` can be reached (``target`` itself excluded, as networkx's ``ancestors``)."""
    into: dict[str, list[str]] = {}
    for u, v, *_ in edges:
        into.setdefault(v, []).append(u)
    seen: set[str] = set()
    stack = [target]
    while stack:
        for u in into.get(stack.pop(), ()):
            if u not in seen:
                seen.add(u)
                stack.append(u)
    seen.discard(target)
    return seen


def point_text(p: tuple[float, ...]) -> str:
    """``(6.27, 5.18)``: a via-point with three significant decimals."""
    return "(" + ", ".join(f"{v:.3g}" for v in p) + ")"


def with_legs(
    h: HybridAutomaton,
    legs: Mapping[str, tuple[tuple[Mode, Guard], ...]],
    replaced: Mapping[str, Mode] | None = None,
) -> HybridAutomaton:
    """The automaton with each reach mode ``q`` in ``legs`` preceded by its legs (a guided approach).

    ``legs[q]`` lists (leg mode, its arrive guard). Edges that entered ``q`` enter its first leg;
    leg k arrives in leg k + 1 and the last leg in ``q``; every leg has a violation edge (its
    deadline, the mode's avoided sets). The mode order is kept, legs just before their mode;
    ``replaced`` swaps modes for new values of the same name (a guided reach's own flow).
    """
    modes: list[Mode] = []
    swap = replaced or {}
    for m in h.mode_table:
        modes.extend(leg for leg, _ in legs.get(m.name, ()))
        modes.append(swap.get(m.name, m))
    first = {q: ls[0][0].name for q, ls in legs.items() if ls}
    edges: list[Transition] = [(u, first.get(v, v), g, r) for u, v, g, r in h.transition_table]
    for q, ls in legs.items():
        for i, (leg, arrive) in enumerate(ls):
            nxt = ls[i + 1][0].name if i + 1 < len(ls) else q
            edges.append((leg.name, nxt, arrive, Reset()))
            violation = Guard("violation", sets=leg.invariant.free_of, time_text=leg.flow.by_text(True))
            edges.append((leg.name, "violated", violation, Reset()))
    out = HybridAutomaton(
        tuple(modes),
        tuple(edges),
        first.get(h.initial, h.initial),
        h.dimension,
        h.start,
        h.decomposition,
        h.decomposition_numeric,
        dict(h.event_windows),
        dict(h.balls),
    )
    out.validate()
    return out


@lru_cache(maxsize=256)
def compact_names(names: tuple[str, ...]) -> str:
    """``('B', 'O1', 'O2', 'O3')`` → ``'B, O1..O3'`` (runs of numbered names folded)."""
    out: list[str] = []
    i = 0
    items = list(names)
    while i < len(items):
        m = re.fullmatch(r"([A-Za-z_]+)(\d+)", items[i])
        j = i
        if m:
            stem, n = m.group(1), int(m.group(2))
            while j + 1 < len(items) and items[j + 1] == f"{stem}{n + (j + 1 - i)}":
                j += 1
        if j - i < 2:  # runs of one or two stay as they are
            out.extend(items[i : j + 1])
        else:
            out.append(f"{items[i]}..{items[j]}")
        i = j + 1
    return ", ".join(out)


def _effective_releases(s: Schedule, v: Visit) -> tuple[At, ...]:
    """Drop release bounds that another bound always dominates."""
    keep: list[At] = []
    for b in v.releases:
        if any(o is not b and s.surely_before(b, o) and not s.surely_before(o, b) for o in v.releases):
            continue
        if any(o is not b and o == b for o in keep):
            continue
        keep.append(b)
    return tuple(keep)


@dataclass
class _Chain:
    """The chain of modes being built for one schedule (:func:`build`'s steps).

    ``modes`` pairs each mode with the visit it serves (``None`` for a leave mode); ``position`` is the
    region the robot is in (``None``: x0 or a standoff point), ``prev_end`` when the last mode ends.
    """

    s: Schedule
    obstacles: tuple[str, ...]
    world: World | None
    modes: list[tuple[Mode, Visit | None]] = field(default_factory=list)
    names: dict[str, int] = field(default_factory=dict)
    position: str | None = None
    at_start: bool = True
    prev_end: At = field(default_factory=lambda: At(0.0))

    def name(self, kind: ModeKind, region: str) -> str:
        key = f"{kind}:{region}"
        self.names[key] = self.names.get(key, 0) + 1
        n = self.names[key]
        return key if n == 1 else f"{key}#{n}"

    def ensure_clear(self, free_of: tuple[str, ...], toward: str | None) -> None:
        """Insert a leave mode when the robot may be inside a set the next mode avoids."""
        s, world, obstacles = self.s, self.world, self.obstacles
        inside: list[str] = []
        if self.position is not None:
            inside = [n for n in free_of if n == self.position or _overlaps(world, self.position, n)]
        elif self.at_start and world is not None:
            x0 = world.start
            inside = [n for n in free_of if math.dist(x0, world.ball(n).center) <= world.ball(n).radius]
        if not inside:
            return
        left = self.position if self.position is not None else inside[0]
        opens = _opening(s, inside, self.prev_end)
        budget = max(2.0 * leave_time(world, left), 1.0)
        deadline = _leave_deadline(s, self.prev_end, opens, budget, left)
        avoid = tuple(n for n in free_of if n not in inside) + tuple(
            o for o in obstacles if o not in free_of and o not in inside
        )
        point = PointGoal(f"standoff({left})", None, 0.0)
        if world is not None:
            goal = world.ball(toward).center if toward is not None else None
            try:
                ball = standoff(world, left, tuple(dict.fromkeys((*free_of, *obstacles))), goal)
            except ValueError as e:
                raise ScheduleError(str(e)) from None
            point = PointGoal(f"standoff({left})", ball.center, ball.radius)
        mode = Mode(
            self.name("leave", left),
            "leave",
            Flow(point=point, deadline=deadline, avoid=avoid),
            Invariant(until=deadline, free_of=avoid),
            left,
            self.prev_end,
            None,
        )
        self.modes.append((mode, None))
        self.position, self.at_start = None, False

    def add_visit(self, v: Visit) -> None:
        """The modes of one visit: a wait for the end of its region's avoid window when the robot would
        come too early, the reach, and the task of a hold (each after a leave mode where needed)."""
        s, obstacles = self.s, self.obstacles
        entry = At(0.0, v.id)
        go = [b for b in v.go if not s.surely_before(b, self.prev_end)]
        if go:
            go_at = max(go, key=lambda b: (s.latest(b), s.earliest(b)))
            free = _avoided(s, self.prev_end, go_at, obstacles)
            self.ensure_clear(free, v.region)
            wait = Mode(
                self.name("wait", v.region),
                "wait",
                Flow(),
                Invariant(until=go_at, free_of=free),
                v.region,
                self.prev_end,
                go_at,
            )
            self.modes.append((wait, v))
            self.prev_end = go_at
        free = _avoided(s, self.prev_end, entry, obstacles)
        self.ensure_clear(free, v.region)
        reach = Mode(
            self.name("reach", v.region),
            "reach",
            Flow(attract=v.region, deadline=v.deadline, avoid=free),
            Invariant(until=v.deadline, free_of=free),
            v.region,
            self.prev_end,
            entry,
        )
        self.modes.append((reach, v))
        self.position, self.at_start = v.region, False
        self.prev_end = entry
        if v.hold_end is not None:
            avoid = _avoided(s, entry, v.hold_end, obstacles)
            task = Mode(
                self.name("task", v.region),
                "task",
                Flow(task=v.region, avoid=avoid),
                Invariant(until=v.hold_end, free_of=avoid),
                v.region,
                entry,
                v.hold_end,
            )
            self.modes.append((task, v))
            self.prev_end = v.hold_end

    def finish(self) -> tuple[Mode, Mode]:
        """``done`` (resting outside every set avoided after the plan, after a leave mode where needed)
        and ``violated``."""
        later = tuple(n for n in _avoided(self.s, self.prev_end, At(math.inf), ()) if n not in self.obstacles)
        self.ensure_clear(later, None)
        done = Mode("done", "done", Flow(), Invariant(free_of=later), None, self.prev_end, None)
        violated = Mode("violated", "violated", Flow(), Invariant(), None, None, None)
        return done, violated


def build(
    s: Schedule,
    *,
    obstacles: tuple[str, ...] = (),
    dimension: int | None = None,
    start: tuple[float, ...] | None = None,
    world: World | None = None,
) -> HybridAutomaton:
    """Build the automaton of a schedule (Figs. 2–4, with wait and leave modes).

    Per visit: a ``wait`` mode when the region is avoided until after the previous mode ends (the
    robot holds still outside every set avoided meanwhile, then goes), the ``reach`` mode and, with
    a hold, the ``task`` mode. Before any mode that avoids a set the robot may be in (the region
    just reached or held, or a region around x0), a ``leave`` mode drives it to a standoff point
    outside by the time that set's avoid window opens; the final ``done`` rests outside every set
    avoided after the plan ends. Sets are avoided in a mode when their window may overlap it.

    The steps: the chain of modes (:class:`_Chain`: ``add_visit`` per visit, then ``finish``),
    its transitions (:func:`_transitions`), the decomposition text and the event windows
    (:func:`_decomposition_text`, :func:`_event_windows`); the result is validated.

    Parameters
    ----------
    s : Schedule
    obstacles : tuple of str
        The world's obstacles: avoided in every mode (u_β), always (CDC Fig. 3).
    dimension, start : optional
        X = ℝⁿ and x0, when a world is known.
    world : World, optional
        Geometry for standoff points and for the switch checks of :meth:`HybridAutomaton.validate`.

    Raises
    ------
    ScheduleError
        When a region cannot be left before its avoid window opens.
    """
    c = _Chain(s, obstacles, world)
    for v in s.visits:
        c.add_visit(v)
    done, violated = c.finish()
    chain = c.modes
    modes = (*(m for m, _ in chain), done, violated)
    initial = chain[0][0].name if chain else "done"
    symbolic, numeric = _decomposition_text(s, obstacles)
    balls = {n: world.ball(n) for n in world.names} if world is not None else {}
    h = HybridAutomaton(
        modes, _transitions(s, chain), initial, dimension, start, symbolic, numeric, _event_windows(s), balls
    )
    h.validate()
    return h


def _transitions(s: Schedule, chain: list[tuple[Mode, Visit | None]]) -> tuple[Transition, ...]:
    """The edges of the chain: each mode's way on (entry, arrival at a standoff, a clock) to the next
    mode (the last to ``done``) and its violation edge (a deadline, an avoided set)."""
    edges: list[Transition] = []
    for i, (m, of) in enumerate(chain):
        nxt = chain[i + 1][0].name if i + 1 < len(chain) else "done"
        if m.kind == "reach":
            assert of is not None
            enter = Guard(
                "enter",
                of.region,
                not_before=tuple(
                    b
                    for b in _effective_releases(s, of)
                    if m.start is None or not s.surely_before(b, m.start)
                ),
            )
            edges.append((m.name, nxt, enter, Reset(of.id)))
            edges.append(
                (m.name, "violated", Guard("violation", time=of.deadline, sets=m.invariant.free_of), Reset())
            )
        elif m.kind == "leave":
            edges.append((m.name, nxt, Guard("enter", goal=m.flow.point), Reset()))
            edges.append(
                (
                    m.name,
                    "violated",
                    Guard("violation", time=m.flow.deadline, sets=m.invariant.free_of),
                    Reset(),
                )
            )
        else:
            assert m.invariant.until is not None
            edges.append((m.name, nxt, Guard("elapsed", time=m.invariant.until), Reset()))
            if m.invariant.free_of:
                edges.append((m.name, "violated", Guard("violation", sets=m.invariant.free_of), Reset()))
    return tuple(edges)


def _event_windows(s: Schedule) -> dict[str, str]:
    """What each event τᵢ is: the first entry into its region within its window (Remark 4), and the
    conjuncts whose visits it serves as well (:mod:`mitlnav.plan.merge`), with why."""
    out: dict[str, str] = {}
    for v in s.visits:
        text = f"first entry into {v.region} in [{', '.join(str(b) for b in _effective_releases(s, v))}, {v.deadline}]"
        text += "".join(
            f" (due by {b} in its conjunct, moved earlier to leave the next leg time)"
            for e, b in s.moved
            if e == v.id
        )
        for m in s.merged:
            if m.kept == v.id:
                where = (
                    f" (line {m.dropped.span.line}, column {m.dropped.span.column})"
                    if m.dropped.span.line
                    else ""
                )
                verb = "also serves" if m.why == "implied" else "also serves, met in one visit,"
                text += f"; {verb} {_visit_text(m.dropped)}{where}: {m.reason}"
        out[v.id] = text
    return out


def _visit_text(v: Visit) -> str:
    """A visit in the paper's τ notation: ``◇[0,5] B``, ``◇[0,5] B ∧ □[τ,τ+3] B``, ``□[2,4] B``."""
    window = ", ".join(str(b) for b in v.releases) if len(v.releases) != 1 else str(v.releases[0])
    reach = f"◇[{window},{v.deadline}] {v.region}"
    h = v.hold_end
    if h is None:
        return reach
    if h.event == v.id:
        return f"{reach} ∧ □[{tau_text(v.id)},{h}] {v.region}"
    return f"□[{v.deadline},{h}] {v.region}"


def _overlaps(world: World | None, a: str, b: str) -> bool:
    """Whether the balls of two named sets share a point (``False`` without a world)."""
    if world is None:
        return False
    return _overlap(world.ball(a), world.ball(b))


def _opening(s: Schedule, names: list[str], after: At) -> list[At]:
    """Starts of the avoid windows of ``names`` that have not surely ended by ``after``."""
    out: list[At] = []
    for a in s.avoids:
        if a.region in names and not s.surely_before(a.end, after):
            out.append(a.start)
    return out


def _leave_deadline(s: Schedule, prev_end: At, opens: list[At], budget: float, region: str) -> At:
    """When a leave mode must have reached its standoff: ``prev_end + budget``, or earlier when an
    avoid window opens first (as a bound on the same clock when it can be, else the budget shrunk)."""
    best = prev_end.shifted(budget) if prev_end.event or prev_end.offset else At(budget)
    for o in opens:
        if o.event == prev_end.event:
            if o.offset <= prev_end.offset:
                raise ScheduleError(
                    f"{region} must be left at once: its avoid window opens at {o} when the robot is still in it"
                )
            if o.offset < best.offset:
                best = At(o.offset, o.event, o.text)
            continue
        room = s.earliest(o) - s.latest(prev_end)
        if room <= 0:
            raise ScheduleError(
                f"no time to leave {region}: its avoid window may open at {o} before the robot is done there"
            )
        if room < best.offset - prev_end.offset:
            best = prev_end.shifted(room) if prev_end.event or prev_end.offset else At(room)
    return best


def _avoided(s: Schedule, start: At, end: At, obstacles: tuple[str, ...]) -> tuple[str, ...]:
    """Sets avoided in a mode spanning [start, end]: world obstacles plus every avoid window that may overlap."""
    names: dict[str, None] = {}
    for a in s.windowed_avoids:
        if not (s.surely_before(end, a.start) or s.surely_before(a.end, start)):
            names.setdefault(a.region)
    for n in s.permanent_avoids:
        names.setdefault(n)
    regions = [n for n in names if n not in obstacles]
    rest = [n for n in names if n in obstacles] + [o for o in obstacles if o not in names]
    return tuple(regions + sorted(rest, key=_natural))


def _natural(name: str) -> tuple[str, int]:
    m = re.fullmatch(r"(.*?)(\d+)", name)
    return (m.group(1), int(m.group(2))) if m else (name, -1)


def _window(a: At, b: At, numeric: bool) -> str:
    f = (lambda x: x.numeric()) if numeric else str
    return f"[{f(a)},{f(b)}]"


def _decomposition_text(s: Schedule, obstacles: tuple[str, ...]) -> tuple[str, str]:
    """The decomposition in the paper's τ notation (Section IV-C, below eq. 37)."""
    out: list[str] = []
    for numeric in (False, True):
        terms: list[str] = []
        used: set[int] = set()
        for v in s.visits:
            for rel in _effective_releases(s, v):
                terms.append(f"◇{_window(rel, v.deadline, numeric)} {v.region}")
            if v.hold_end is not None:
                terms.append(f"□{_window(At(0.0, v.id), v.hold_end, numeric)} {v.region}")
            for i, a in enumerate(s.avoids):  # avoids whose window closes at this visit's events
                if i not in used and a.end.event == v.id:
                    used.add(i)
                    terms.append(f"□{_window(a.start, a.end, numeric)} ¬{a.region}")
        forever: list[str] = []
        for i, a in enumerate(s.avoids):
            if i in used:
                continue
            if a.start.offset == 0 and a.start.event is None and math.isinf(a.end.offset):
                forever.append(a.region)
            else:
                terms.append(f"□{_window(a.start, a.end, numeric)} ¬{a.region}")
        forever += [o for o in obstacles if o not in forever]
        forever.sort(key=_natural)
        if forever and all(re.fullmatch(r"O\d+", o) for o in forever) and len(forever) > 2:
            terms.append(f"⋀ □¬Oᵢ ({compact_names(tuple(forever))})")
        else:
            terms.extend(f"□¬{o}" for o in forever)
        out.append(" ∧ ".join(terms) if terms else "⊤")
    return out[0], out[1]
