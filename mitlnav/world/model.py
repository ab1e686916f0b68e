"""World value types: the workspace ball, obstacles, regions with their tasks, controller options.

Responsibility: the immutable :class:`World` and the values it is made of (paper eq. 1–2,
Defs. 5–6, Assumption 4). No loading (:mod:`mitlnav.world.loader`) and no geometry
(:mod:`mitlnav.world.geometry`) here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from mitlnav.frozen import FrozenDict

__all__ = [
    "Ball",
    "Circle",
    "Converge",
    "Hold",
    "Task",
    "Region",
    "Obstacle",
    "Phase",
    "ControllerOptions",
    "Robot",
    "RobotModel",
    "Disturbance",
    "DisturbanceKind",
    "SimulationOptions",
    "World",
    "DEFAULT_MARGIN",
    "DEFAULT_LOOKAHEAD",
    "DEFAULT_MAX_SPEED",
    "CIRCLE_RADIAL_GAIN",
    "HOLD_PULL",
]

#: Under a disturbance bound d, a hold (a region without a task, or ``hold``) pulls toward the region's
#: centre by the finite-time law u = −k√‖e‖ê with k = HOLD_PULL·d/√aim: at the aim radius the pull is
#: HOLD_PULL·d, so ‖e‖ shrinks against any ‖w‖ ≤ d until the robot is within aim/HOLD_PULL² of the centre.
HOLD_PULL = 2.0

#: The robustness (metres) a plan must guarantee when the world file does not ask for another.
DEFAULT_MARGIN = 1e-3

#: The circle task's radial correction gain: its radius error decays at this rate (1/s).
CIRCLE_RADIAL_GAIN = 1.0

#: ℓ of the unicycle's near-identity diffeomorphism when ``robot.lookahead`` is not given.
DEFAULT_LOOKAHEAD = 0.1

#: The speed limit (m/s) of a world that names none: a brisk mobile base. A world opts out with
#: ``robot: {max_speed: null}`` (the paper's Section V, whose fields ask for 12.8 m/s, does).
DEFAULT_MAX_SPEED = 2.0

RobotModel = Literal["single_integrator", "unicycle"]
DisturbanceKind = Literal["random", "constant"]
#: The task laws of Section V, as a region's ``task:`` names them.
TaskKind = Literal["circle", "converge", "hold"]
#: The circle task's sense of rotation.
Direction = Literal["clockwise", "counterclockwise"]


@dataclass(frozen=True, slots=True)
class Ball:
    """A closed ball ``{x : ‖x − center‖ ≤ radius}`` (paper eq. 2, Def. 5)."""

    center: tuple[float, ...]
    radius: float


@dataclass(frozen=True, slots=True)
class Circle:
    """Task: circle the centre at the activation distance (Section V, task A)."""

    speed: float = 2.0
    direction: Direction = "clockwise"


@dataclass(frozen=True, slots=True)
class Converge:
    """Task: finite-time convergence to the centre, ``u = −k‖e‖^{-1/2} e`` (Section V, task B)."""

    gain: float = 0.9428090415820634  # (2/3)√2, the paper's k_b


@dataclass(frozen=True, slots=True)
class Hold:
    """Task: stay where the robot is (``u = 0`` plus obstacle fields)."""


Task = Circle | Converge | Hold


@dataclass(frozen=True, slots=True)
class Region:
    """A region proposition p ∈ P (Def. 5), with the task of its q ∈ Q (Def. 6, Assumption 4), if any."""

    name: str
    ball: Ball
    task: Task | None = None


@dataclass(frozen=True, slots=True)
class Obstacle:
    """An obstacle O_i (eq. 2): avoided in every mode, always checked."""

    name: str
    ball: Ball


@dataclass(frozen=True, slots=True)
class Phase:
    """A per-region override of the u_γ parameters (eqs. 7–9), e.g. the CDC paper's values."""

    rho0: float
    rho_inf: float
    l: float  # noqa: E741 - the paper's symbol


@dataclass(frozen=True, slots=True)
class ControllerOptions:
    """Controller parameters (docs/design.md §4, ``controller:``); ``delta=None`` means auto = 0.9·r̄ per mode.

    ``band`` switches on the widened Mᵢ band of docs/numerics.md §5 (see
    :class:`mitlnav.control.fields.Repel`); it is on by default.
    """

    k: float = 1.0
    delta: float | None = None
    phases: Mapping[str, Phase] = field(default_factory=dict)
    band: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "phases", FrozenDict(self.phases))


@dataclass(frozen=True, slots=True)
class Robot:
    """The robot's body and kinematics (world file ``robot:``).

    ``radius`` is the body's (obstacles and avoided sets are inflated by it, the workspace
    deflated); ``max_speed`` bounds ‖u‖ (:data:`DEFAULT_MAX_SPEED` unless the world says otherwise;
    ``None``: unbounded, as the paper assumes); ``model`` is ``single_integrator`` (ẋ = u, any
    dimension) or ``unicycle`` (ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω, 2-D), whose point ℓ = ``lookahead``
    ahead of the axle follows the vector field, with |ω| ≤ ``max_turn_rate`` (``None``: unbounded).

    The control loop (docs/robot.md): ``control_rate`` (Hz; ``None``: the continuous-time reference)
    at which the robot reads its pose and sends a command it holds until the next; ``latency`` (s)
    from the pose's stamp to the command taking effect; ``localization_noise`` (m), a bound on the
    pose's position error; and the base's own response to a command, a first-order lag of time
    constant ``response_time`` (s) with ‖acceleration‖ ≤ ``max_accel`` (m/s², ``None``: unbounded).
    """

    radius: float = 0.0
    max_speed: float | None = DEFAULT_MAX_SPEED
    model: RobotModel = "single_integrator"
    lookahead: float = DEFAULT_LOOKAHEAD
    max_turn_rate: float | None = None
    control_rate: float | None = None
    latency: float = 0.0
    localization_noise: float = 0.0
    response_time: float = 0.0
    max_accel: float | None = None

    @property
    def is_unicycle(self) -> bool:
        """True for the differential-drive model (state x, y, θ)."""
        return self.model == "unicycle"

    @property
    def sampled(self) -> bool:
        """True when the robot runs its controller in a sampled loop (``control_rate`` given)."""
        return self.control_rate is not None

    @property
    def period(self) -> float:
        """The control period 1/``control_rate`` (s); 0 for the continuous-time reference."""
        return 1.0 / self.control_rate if self.control_rate is not None else 0.0


@dataclass(frozen=True, slots=True)
class Disturbance:
    """A bounded additive disturbance w(t), ‖w(t)‖ ≤ ``bound``, on the velocity (``simulation.disturbance``).

    ``random``: a seeded smooth signal (a sum of random sinusoids scaled so that ‖w‖ ≤ bound);
    ``constant``: a drift of magnitude ``bound`` along ``direction`` (a unit vector; ``None`` means a
    direction drawn from ``seed``).
    """

    bound: float
    kind: DisturbanceKind = "random"
    seed: int = 0
    direction: tuple[float, ...] | None = None


#: The largest length (coordinate, radius, δ) a world or a trajectory may use, in metres: the vector
#: fields square distances and multiply squares (eqs. 15, 29–32), far from the float range (1.8e308).
MAX_LENGTH = 1e100
#: The smallest ``simulation.rtol``: RK45 raises anything below 100 ulp (2.2e-14) with a warning.
MIN_RTOL = 1e-13
#: The smallest ``simulation.max_step`` in seconds (one second of motion is then a million steps).
MIN_MAX_STEP = 1e-6


@dataclass(frozen=True, slots=True)
class SimulationOptions:
    """Integrator settings, watchdogs and the disturbance (world file ``simulation:``, docs/design.md §4).

    The watchdogs bound every run: ``max_rhs_evaluations`` is the work budget (the bundled examples
    need under 3 000; RK45 takes six per step) and ``max_wall_time`` a safety net in seconds. ``rtol``
    and ``max_step`` have floors (:data:`MIN_RTOL`, :data:`MIN_MAX_STEP`) below which RK45 cannot
    make progress within any budget.
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = 0.05
    max_rhs_evaluations: int = 300_000
    max_wall_time: float = 15.0
    disturbance: Disturbance | None = None


@dataclass(frozen=True, slots=True)
class PlannerOptions:
    """Planner settings (world key ``planner:``).

    ``hold_window`` is the entry window of ``◇_[a,b] □_[0,h] q``: ``"exact"`` (entry by b, what the
    semantics needs) or ``"paper"`` (entry by b − h, as the paper's eq. (33) writes it; Section V).
    """

    hold_window: str = "exact"


@dataclass(frozen=True, slots=True)
class World:
    """A validated world: everything the planner, the simulator and the monitor need besides the formula.

    ``formula_text`` is the spec's text and ``spec_name`` the name to show in diagnostics (the spec
    file's path, or ``"<path>:formula"`` for an inline ``formula:``); ``path`` and ``spec_path`` are the
    files read (outputs must never replace them). ``robot`` is the body and its kinematics; ``margin``
    (metres, > 0) is the robustness every plan must guarantee; ``notes`` are the loader's deprecations.
    ``frame`` is the coordinate frame of the world's positions (``frame: map``): a robot's log must
    give its poses in it; None (the default) accepts any one frame (docs/logs.md).
    """

    workspace_radius: float
    start: tuple[float, ...]
    regions: Mapping[str, Region]
    obstacles: Mapping[str, Obstacle]
    controller: ControllerOptions = field(default_factory=ControllerOptions)
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    robot: Robot = field(default_factory=Robot)
    margin: float = DEFAULT_MARGIN
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    notes: tuple[str, ...] = ()
    formula_text: str = ""
    spec_name: str = "<spec>"
    path: Path | None = None
    spec_path: Path | None = None
    frame: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "regions", FrozenDict(self.regions))
        object.__setattr__(self, "obstacles", FrozenDict(self.obstacles))

    @property
    def source_files(self) -> tuple[Path, ...]:
        """The files this world was read from: the world file and the spec file it names (if any)."""
        return tuple(p for p in (self.path, self.spec_path) if p is not None)

    @property
    def dimension(self) -> int:
        """The workspace dimension n = len(start) >= 2."""
        return len(self.start)

    def ball(self, name: str) -> Ball:
        """The ball of a region or an obstacle, by name."""
        if name in self.regions:
            return self.regions[name].ball
        return self.obstacles[name].ball

    @property
    def names(self) -> tuple[str, ...]:
        """Every region and obstacle name, regions first, in file order."""
        return (*self.regions, *self.obstacles)
