"""The ``mitlnav`` command line: a thin shell over :mod:`mitlnav.api`.

Responsibility: read arguments, call the API, print. Exit codes (docs/design.md §6): 0 ok or
satisfied, 1 violated (or undecided), 2 bad input. Every :class:`~mitlnav.errors.MitlError` is printed once, by the command
group, as ``error: …`` on stderr with exit code 2; anything else is a bug and keeps its traceback.
Outputs are checked with :func:`mitlnav.files.check_outputs` against every input (the world, the spec
it names) and each other before the work starts: files the user already has are never overwritten
without ``--force``, an input never; they are written through a :class:`~mitlnav.files.Staging`, all
or none. The run report is :mod:`mitlnav.io.report`'s.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn, TypeVar

import click

from mitlnav import extras
from mitlnav.errors import MitlError, SimulationError, fold_repeats
from mitlnav.files import Staging, check_outputs

F = TypeVar("F", bound=Callable[..., Any])


def _fail(message: str) -> NoReturn:
    click.echo(f"error: {message}", err=True)
    sys.exit(2)


def _branch_lines(branches: Any) -> list[str]:
    """The alternatives of a disjunction: which one is planned and why the others lost."""
    if not branches:
        return []
    out = [
        f"disjunction: {len(branches)} alternatives (bounded DNF); the verdict checks the original formula"
    ]
    for b in branches:
        out.append(f"  {'planned' if b.chosen else 'not planned'}: {b.text}  ({b.reason})")
    return out


def _warn(lines: tuple[str, ...] | list[str]) -> None:
    for w in fold_repeats(lines):
        click.echo(f"warning: {w}", err=True)


def _guided(lines: tuple[str, ...]) -> None:
    for g in lines:
        click.echo(f"guidance: {g}", err=True)


class _Commands(click.Group):
    """The command group: every :class:`MitlError` a command raises is reported once, here, as exit 2,
    and so is a usage error (an unknown option, a folder given for a file): ``error: …``, exit 2."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except MitlError as e:
            _fail(e.render())

    def main(self, *args: Any, **kwargs: Any) -> Any:
        if kwargs.get("standalone_mode", True) is False:
            return super().main(*args, **kwargs)
        kwargs["standalone_mode"] = False
        try:
            code = super().main(*args, **kwargs)
        except click.UsageError as e:
            if e.ctx is not None:
                click.echo(e.ctx.get_usage(), err=True)
                click.echo(f"Try '{e.ctx.command_path} --help' for help.", err=True)
            _fail(e.format_message())
        except click.ClickException as e:
            click.echo(f"error: {e.format_message()}", err=True)
            sys.exit(e.exit_code)
        except click.Abort:
            click.echo("aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="mitlnav", prog_name="mitlnav")  # read from the metadata when asked
def main() -> None:
    """Plan, simulate and check robot missions written in MITL.

    \b
    mitlnav compile SPEC.mitl|WORLD.yaml decompose and build the hybrid automaton
    mitlnav simulate WORLD.yaml          run the plan in a world and check the run
    mitlnav check WORLD.yaml TRAJ.csv    check any trajectory against the world's spec
    mitlnav sweep WORLD.yaml --starts N  run the plan from many starts, check every run
    mitlnav monitor WORLD.yaml < LOG     check a log while it is written

    Exit codes: 0 ok / satisfied, 1 violated or undecided, 2 bad input.
    """


@main.command("compile")
@click.argument(
    "spec", metavar="SPEC|WORLD|-", type=click.Path(path_type=Path, dir_okay=False, allow_dash=True)
)
@click.option(
    "--world",
    "-w",
    type=click.Path(path_type=Path, dir_okay=False),
    help="World file: names, obstacles, preflight.",
)
@click.option(
    "--format", "fmt", type=click.Choice(["text", "json", "dot"]), default="text", show_default=True
)  # the names of mitlnav.io.export.FORMATS (listed here so that --help does not import the exporter)
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, dir_okay=False), help="Write here instead of stdout."
)
@click.option("--force", is_flag=True, help="Overwrite an existing output file.")
@click.option(
    "--hold-window",
    type=click.Choice(["exact", "paper"]),
    default=None,
    help="Entry window of F[a,b] G[0,h] q: by b (exact, default) or by b-h (paper's eq. 33); "
    "default: the world's planner.hold_window.",
)
def compile_cmd(
    spec: Path, world: Path | None, fmt: str, output: Path | None, force: bool, hold_window: str | None
) -> None:
    """Parse a spec, decompose it (eqs. 33, 35), schedule it and print the hybrid automaton.

    \b
    The spec is a .mitl file, a world file (.yaml, .yml: its formula: or spec:, and the world
    itself, as with --world), or - for the spec's text on standard input.
    """
    from mitlnav import api
    from mitlnav.io import export

    s, w, inputs = _compile_inputs(spec, world)
    if output is not None:
        check_outputs([output], inputs, force=force)
    p = api.plan(s, w, hold_window=hold_window)
    _warn(p.warnings)
    _guided(p.guidance_notes)
    choice = _branch_lines(p.branches)
    unnamed = _unnamed_obstacles(s, w)
    name = "<stdin>" if str(spec) == "-" else str(spec)
    shown = p.example or p.automaton
    title = f"{name}: {len(p.schedule.visits)} visit(s), {len(shown.Q)} modes"
    if p.example is not None:  # the legs are those flown from the world's start
        choice = [
            *choice,
            "the legs (reach:…@k) are an example, from the world's start: a reach is routed afresh from "
            "wherever the robot is when it is flown (docs/guidance.md)",
        ]
    if w is not None and w.robot.sampled:  # the rate each leg needs in the world's loop (docs/robot.md)
        from mitlnav.plan.feasibility import rates_needed

        choice = [*choice, f"control loop at {w.robot.control_rate:g} Hz; the rate each leg needs:"]
        choice += [f"  {n.mode}: {n.rate:.3g} Hz ({n.why})" for n in rates_needed(shown, w)]
    stem = "stdin" if str(spec) == "-" else spec.stem
    text = export.render(fmt, shown, title="\n".join([title, *choice, *unnamed]), name=stem)
    if fmt != "text":
        for line in [*choice, *unnamed]:
            click.echo(f"note: {line.strip()}", err=True)
    if output is not None:
        with Staging() as st:
            st.temp(output).write_text(text, encoding="utf-8")
        click.echo(f"wrote {output}", err=True)
    else:
        click.echo(text, nl=False)


_WORLD_SUFFIXES = (".yaml", ".yml")


def _compile_inputs(spec: Path, world: Path | None) -> tuple[Any, Any, list[Path]]:
    """The spec, the world (or ``None``) and the files read, for ``compile SPEC|WORLD|- [--world W]``."""
    from mitlnav import api

    if str(spec) == "-":
        from mitlnav.files import SPEC_LIMIT

        cap = SPEC_LIMIT.bytes
        text = sys.stdin.read(cap + 1)  # characters: at least as many as the bytes of a file's cap
        if len(text) > cap:
            raise MitlError(
                f"<stdin>: the spec is larger than {cap} bytes (raise {SPEC_LIMIT.variable} to read it)"
            )
        s = api.parse_spec(text.removeprefix("\ufeff"), "<stdin>")
        w = api.load_world(world) if world else None
        return s, w, list(w.source_files) if w else []
    if spec.suffix.lower() in _WORLD_SUFFIXES:
        if world is not None:
            raise MitlError(
                f"{spec} is a world file, and --world {world} gives another: give the world once "
                "(compile WORLD, or compile SPEC --world WORLD)"
            )
        w = api.load_world(spec)
        return api.spec_of_world(w), w, list(w.source_files)
    s = api.read_spec(spec)
    w = api.load_world(world) if world else None
    return s, w, [spec, *(w.source_files if w else ())]


def _unnamed_obstacles(spec: Any, world: Any) -> list[str]:
    """A line saying which world obstacles the formula does not name: they are avoided and checked all the same."""
    if world is None or not world.obstacles:
        return []
    from mitlnav.mitl.passes import atoms

    named = atoms(spec.formula)
    others = [o for o in world.obstacles if o not in named]
    if not others:
        return []
    return [
        f"world obstacles the formula does not name ({', '.join(others)}): avoided in every mode all the "
        "same, and checked as G !O"
    ]


@main.command("simulate")
@click.argument("world", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--trajectory",
    "-t",
    "traj_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the trajectory (CSV; Parquet for .parquet / .pq).",
)
@click.option(
    "--plot",
    "plot_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the figures (PNG): FILE and FILE's -distance twin.",
)
@click.option(
    "--rrd",
    "rrd_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the run as a Rerun recording (.rrd) the Rerun viewer opens (needs the ros extra).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
def simulate_cmd(
    world: Path,
    traj_out: Path | None,
    plot_out: Path | None,
    rrd_out: Path | None,
    as_json: bool,
    force: bool,
) -> None:
    """Plan the world's spec, simulate it in the world and check the run.

    Exit 0 only when the plan reached ``done`` and the verdict is satisfied; 1 when the run ended in
    ``violated`` or stalled, the integrator failed, or the verdict is not satisfied; 2 bad input.
    """
    from mitlnav import api
    from mitlnav.io.report import run_json, run_text

    w = api.load_world(world)
    plots: list[Path] = []
    if plot_out is not None:
        extras.require("plot", f"--plot {plot_out}: drawing the figures")
        from mitlnav.io.plot import distance_path

        plots = [plot_out, distance_path(plot_out)]
    outputs = (
        ([traj_out] if traj_out is not None else []) + plots + ([rrd_out] if rrd_out is not None else [])
    )
    if traj_out is not None:
        from mitlnav.io.trajio import is_parquet

        if is_parquet(traj_out):
            extras.require("logs", f"--trajectory {traj_out}: writing Parquet")
    check_outputs(outputs, w.source_files, force=force)
    if rrd_out is not None:
        from mitlnav.io.viewer import require_rerun

        require_rerun()
    spec = api.spec_of_world(w)
    p = api.plan(spec, w)
    _warn(p.warnings)
    _guided(p.guidance_notes)
    try:
        r = api.run(p, w)
    except SimulationError as e:  # a run-time failure of the plan, not bad input
        click.echo(f"error: the run failed: {e.render()}", err=True)
        sys.exit(1)
    _warn(r.notes)
    verdict = api.check(spec, r.trajectory, w)
    with Staging() as st:  # every output, or none: a failure leaves nothing behind
        if traj_out is not None:
            from mitlnav.io.trajio import is_parquet, write_trajectory

            write_trajectory(r.trajectory, st.temp(traj_out), parquet=is_parquet(traj_out))
        if plot_out is not None:
            from mitlnav.io.plot import figure_format, write_figures

            write_figures(w, p.automaton, r, st.temp(plots[0]), st.temp(plots[1]), figure_format(plot_out))
        if rrd_out is not None:
            from mitlnav.io.viewer import write_run

            write_run(w, r, verdict, spec, st.temp(rrd_out), world.stem)
    if as_json:
        click.echo(json.dumps(run_json(r, verdict, p.warnings), indent=2, ensure_ascii=False))
    else:
        click.echo(run_text(str(world), r, verdict))
        for f in outputs:
            click.echo(f"wrote {f}", err=True)
    if r.outcome != "done":
        last = next((m for m in reversed(r.modes) if m.name not in ("done", "violated")), None)
        where = f" in mode {last.name} at t = {last.end:.4g} s" if last is not None else ""
        click.echo(f"error: the plan did not complete ({r.outcome}{where}): {r.reason}", err=True)
    sys.exit(0 if api.accepted(r, verdict) else 1)


def _log_options(fn: F) -> F:
    """The options that say how to read a robot's log (shared by ``check`` and ``monitor``)."""
    for opt in reversed(
        [
            click.option("--time", "time_col", metavar="COL", help="The time column (default t)."),
            click.option(
                "--position",
                "position_cols",
                metavar="COL,COL[,COL]",
                help="The position columns, in order (default x1..xn).",
            ),
            click.option(
                "--mode",
                "mode_col",
                metavar="COL",
                help="The mode column (default: mode, when the log has one; '' for none).",
            ),
            click.option(
                "--time-scale",
                type=float,
                default=None,
                help="Seconds per time unit, e.g. 1e-9 for nanosecond stamps (default 1).",
            ),
            click.option(
                "--topic",
                metavar="NAME",
                help="Bags: the topic of the poses (default: the bag's only pose topic).",
            ),
            click.option(
                "--tf",
                "tf",
                metavar="PARENT:CHILD",
                help="Bags: the pose of frame CHILD in frame PARENT, from /tf and /tf_static.",
            ),
            click.option(
                "--stamp",
                type=click.Choice(["header", "receive"]),
                default=None,
                help="Bags: the messages' header.stamp (default) or the time the bag recorded them.",
            ),
            click.option(
                "--interpolation",
                type=click.Choice(["geometric", "robustness"]),
                default="geometric",
                show_default=True,
                help="Between samples: straight-line motion (exact crossings), or linear robustness.",
            ),
        ]
    ):
        fn = opt(fn)
    return fn


def _log_reader_note(path: Path) -> None:
    """Parquet needs pyarrow (exit 2 without it); a CSV log goes through the line reader (said once)."""
    from mitlnav.io.trajio import is_parquet

    if is_parquet(path):
        extras.require("logs", f"{path}: a Parquet log")
    else:
        extras.fallback_note("logs")


def _columns(
    time_col: str | None, position_cols: str | None, mode_col: str | None, time_scale: float | None
) -> Any:
    from mitlnav.io.trajio import Columns

    pos = None
    if position_cols is not None:
        pos = tuple(c.strip() for c in position_cols.split(","))
        if not all(pos):
            _fail(f"--position {position_cols!r}: name every column, separated by commas")
    return Columns(
        time=time_col, position=pos, mode=mode_col, time_scale=1.0 if time_scale is None else time_scale
    )


def _bag_options(
    log: Path | None, topic: str | None, tf: str | None, stamp: str | None, table_options: dict[str, Any]
) -> Any:
    """The options of a bag (``--topic``, ``--tf``, ``--stamp``) when ``log`` is one, else None; the
    options of the other kind of log are refused, so that none is silently ignored."""
    from mitlnav.io.bags import BagOptions, is_bag

    bag = log is not None and is_bag(log)
    given = [o for o, v in (("--topic", topic), ("--tf", tf), ("--stamp", stamp)) if v is not None]
    if not bag:
        if given:
            shown = str(log) if log is not None else "standard input"
            raise MitlError(
                f"{', '.join(given)}: for ROS bags and MCAP files (.bag, .db3, .mcap, a ROS 2 bag folder); "
                f"{shown} is read as a CSV or Parquet log"
            )
        return None
    table = [o for o, v in table_options.items() if v is not None]
    if table:
        raise MitlError(
            f"{', '.join(table)}: for CSV and Parquet logs; {log} is a bag, whose poses are read from a "
            "topic (--topic NAME, --tf PARENT:CHILD, --stamp header|receive)"
        )
    frames: tuple[str, str] | None = None
    if tf is not None:
        parts = tf.split(":")
        if len(parts) != 2 or not all(p.strip() for p in parts):
            raise MitlError(f"--tf {tf!r}: expected PARENT:CHILD, e.g. --tf map:base_link")
        frames = (parts[0].strip(), parts[1].strip())
    return BagOptions(topic=topic, tf=frames, stamp=stamp or "header")  # type: ignore[arg-type]


def _table_options(
    time_col: str | None, position_cols: str | None, mode_col: str | None, time_scale: float | None
) -> dict[str, Any]:
    return {"--time": time_col, "--position": position_cols, "--mode": mode_col, "--time-scale": time_scale}


def _read_log(
    log: Path,
    w: Any,
    time_col: str | None,
    position_cols: str | None,
    mode_col: str | None,
    time_scale: float | None,
    topic: str | None,
    tf: str | None,
    stamp: str | None,
) -> Any:
    """A log file as a trajectory: a bag through ``--topic`` / ``--tf`` / ``--stamp``, else a table."""
    bag = _bag_options(log, topic, tf, stamp, _table_options(time_col, position_cols, mode_col, time_scale))
    if bag is not None:
        from mitlnav.io.bags import read_bag

        return read_bag(log, w, bag)
    from mitlnav.io.trajio import read_trajectory

    _log_reader_note(log)
    return read_trajectory(log, w, _columns(time_col, position_cols, mode_col, time_scale))


@main.command("check")
@click.argument("world", type=click.Path(path_type=Path, dir_okay=False))
@click.argument("trajectory", type=click.Path(path_type=Path))
@_log_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
def check_cmd(
    world: Path,
    trajectory: Path,
    time_col: str | None,
    position_cols: str | None,
    mode_col: str | None,
    time_scale: float | None,
    topic: str | None,
    tf: str | None,
    stamp: str | None,
    interpolation: str,
    as_json: bool,
) -> None:
    """Check TRAJECTORY (a CSV or Parquet log, a ROS bag or an MCAP file) against WORLD's spec
    (exit 0 satisfied, 1 violated/undecided).

    \b
    The log's header is t,x1,...,xn[,mode] unless mapped, e.g. for a ROS topic dump:
      mitlnav check world.yaml pose.csv --time %time --time-scale 1e-9 \\
        --position field.pose.position.x,field.pose.position.y
    A bag (.bag, .db3, .mcap, a ROS 2 bag folder) is read from its pose topic:
      mitlnav check world.yaml run.mcap --topic /odom
    Times are reported relative to the log's first stamp (the absolute stamp beside them).
    """
    from mitlnav import api

    w = api.load_world(world)
    spec = api.spec_of_world(w)
    traj = _read_log(trajectory, w, time_col, position_cols, mode_col, time_scale, topic, tf, stamp)
    verdict = api.check(spec, traj, w, interpolation=interpolation, trajectory_name=str(trajectory))  # type: ignore[arg-type]
    if as_json:
        click.echo(json.dumps(verdict.to_json(), indent=2, ensure_ascii=False))
    else:
        _warn(verdict.notes)
        click.echo(verdict.render())
    sys.exit(0 if verdict.satisfied else 1)


@main.command("sweep")
@click.argument("world", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--starts", "n_starts", type=int, help="Run from N starts drawn uniformly in the free space.")
@click.option(
    "--seed",
    type=int,
    default=0,
    show_default=True,
    help="Seed of the --starts draw and of the disturbances.",
)
@click.option("--grid", type=float, help="Run from the lattice points STEP apart in the free space.")
@click.option(
    "--starts-file",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Run from the starts of a CSV file (header x1,…,xn; a sweep's --retry file).",
)
@click.option(
    "--disturbance",
    type=float,
    metavar="D",
    help="Fly every run under a bounded disturbance ‖w‖ ≤ D (m/s): sets the world's simulation.disturbance bound.",
)
@click.option(
    "--disturbance-kind",
    metavar="KIND",
    help="random (a seeded smooth signal; the default) or constant (a drift); the world's kind if it has one.",
)
@click.option(
    "--repeats",
    type=int,
    default=1,
    show_default=True,
    help="Runs per start under the disturbance, each with its own seed (from --seed, the start and the repeat).",
)
@click.option("--workers", type=int, help="Worker processes of the local Dask cluster (default: the cores).")
@click.option("--scheduler", help="Run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:port).")
@click.option(
    "--out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the table (.csv, or .parquet with pyarrow).",
)
@click.option(
    "--retry",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the starts of the failed runs (CSV).",
)
@click.option(
    "--plot",
    "plot_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the robustness map (PNG).",
)
@click.option(
    "--rrd",
    "rrd_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the robustness map as a Rerun recording (.rrd; needs the ros extra).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
def sweep_cmd(
    world: Path,
    n_starts: int | None,
    seed: int,
    grid: float | None,
    starts_file: Path | None,
    disturbance: float | None,
    disturbance_kind: str | None,
    repeats: int,
    workers: int | None,
    scheduler: str | None,
    out: Path | None,
    retry: Path | None,
    plot_out: Path | None,
    rrd_out: Path | None,
    as_json: bool,
    force: bool,
) -> None:
    """Run WORLD's plan from many starts and check every run (exit 0 only when all are satisfied)."""
    import time

    from mitlnav import api

    _check_sweep_options(n_starts, grid, starts_file, workers, seed, out, scheduler)
    w = _sweep_world(world, disturbance, disturbance_kind, repeats)
    outputs = [f for f in (out, retry, plot_out, rrd_out) if f is not None]
    check_outputs(outputs, [*w.source_files, *([starts_file] if starts_file else [])], force=force)
    if plot_out is not None:
        extras.require("plot", f"--plot {plot_out}: drawing the map")
    if rrd_out is not None:
        from mitlnav.io.viewer import require_rerun

        require_rerun()
    # the starts (and their options) are checked before the plan is built and its warnings printed
    starts, how = _sweep_starts(w, n_starts, grid, starts_file, seed, repeats)
    p = api.plan(api.spec_of_world(w), w)
    if not as_json:
        _warn(p.warnings)
    extras.fallback_note("fast")
    client, where = _sweep_client(scheduler, workers, len(starts) * repeats)
    began = time.perf_counter()
    table = _run_sweep(p, w, starts, client, scheduler is None, repeats, seed, show_bar=not as_json)
    elapsed = time.perf_counter() - began
    _write_sweep_outputs(table, w, world, out, retry, plot_out, rrd_out)
    if as_json:
        from mitlnav import sweep as sw

        doc = {"summary": table.summary().to_json(), "columns": table.columns(), "rows": sw.json_rows(table)}
        click.echo(json.dumps(doc, ensure_ascii=False))
    else:
        from mitlnav import sweep as sw

        click.echo(sw.summary_text(str(world), table, how, where, elapsed))
        for f in outputs:
            click.echo(f"wrote {f}", err=True)
    summary = table.summary()
    sys.exit(0 if summary.satisfied == summary.runs else 1)


def _check_sweep_options(
    n_starts: int | None,
    grid: float | None,
    starts_file: Path | None,
    workers: int | None,
    seed: int,
    out: Path | None,
    scheduler: str | None,
) -> None:
    """Step 1 of ``sweep``: the options that need no file — one way to give the starts, a sane
    number of workers, a seed, a table format this installation writes, Dask for ``--scheduler``."""
    from mitlnav import sweep as sw

    chosen = [
        o
        for o, v in (("--starts", n_starts), ("--grid", grid), ("--starts-file", starts_file))
        if v is not None
    ]
    if len(chosen) != 1:
        raise MitlError(
            "give exactly one of --starts N, --grid STEP or --starts-file CSV"
            + (f" (got {', '.join(chosen)})" if chosen else "")
        )
    if workers is not None and workers < 1:
        raise MitlError(f"--workers {workers}: at least one worker is needed")
    if workers is not None and workers > sw.max_workers():
        raise MitlError(
            f"--workers {workers}: more than {sw.max_workers()} worker processes (4 per core this process "
            "may use) would only compete for the cores and their memory"
        )
    sw.check_seed(seed)
    if out is not None:
        sw.check_table_path(out)
    if scheduler is not None:
        extras.require("dask", f"--scheduler {scheduler}: a Dask cluster")


def _sweep_world(world: Path, disturbance: float | None, kind: str | None, repeats: int) -> Any:
    """Step 2: the world, with ``--disturbance`` made its own before planning (the preflight checks
    the tasks against it), and the repeats checked against it."""
    from mitlnav import api
    from mitlnav import sweep as sw

    w = sw.with_disturbance(api.load_world(world), disturbance, kind)
    sw.check_repeats(repeats, w)
    return w


def _sweep_starts(
    w: Any, n_starts: int | None, grid: float | None, starts_file: Path | None, seed: int, repeats: int
) -> tuple[Any, str]:
    """Step 3: the starts (uniform, a grid or a file) and how they were drawn, in words."""
    from mitlnav import sweep as sw

    if n_starts is not None:
        starts, how = sw.uniform_starts(w, n_starts, seed), f"uniform in free space, seed {seed}"
    elif grid is not None:
        starts, how = sw.grid_starts(w, grid), f"grid step {grid:g}"
    else:
        assert starts_file is not None
        starts, how = sw.read_starts(starts_file, w), str(starts_file)
    sw.check_repeats(repeats, w, len(starts))
    return starts, how


def _sweep_client(scheduler: str | None, workers: int | None, runs: int) -> tuple[Any, str]:
    """Step 4: where the runs go — a remote cluster, a local one, or this process (small sweeps, one
    worker, or no Dask installed)."""
    from mitlnav import sweep as sw

    if scheduler is not None:
        return sw.remote_client(scheduler), f"on the cluster at {scheduler}"
    k = workers if workers is not None else sw.default_workers()
    if k > 1 and runs > sw.SERIAL_BELOW:
        if extras.installed("dask"):
            return sw.local_client(k), f"on a local cluster of {k} workers"
        extras.fallback_note("dask")
    return None, "in this process"


def _run_sweep(
    p: Any, w: Any, starts: Any, client: Any, local: bool, repeats: int, seed: int, *, show_bar: bool
) -> Any:
    """Step 5: the runs, with a progress bar on a terminal; the client is closed whatever happens."""
    from mitlnav import api
    from mitlnav import sweep as sw

    bar = None
    if show_bar and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(starts) * repeats, unit="run", file=sys.stderr, smoothing=0.1)

    def advance(n: int) -> None:
        if bar is not None:
            bar.update(n)

    try:
        return api.sweep(
            p,
            w,
            starts,
            client=client,
            progress=advance if bar is not None else None,
            repeats=repeats,
            seed=seed,
        )
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            sw.close_client(client, local=local)


def _write_sweep_outputs(
    table: Any,
    w: Any,
    world: Path,
    out: Path | None,
    retry: Path | None,
    plot_out: Path | None,
    rrd_out: Path | None = None,
) -> None:
    """Step 6: the table, the starts to retry and the map (PNG, Rerun recording), all or none."""
    from mitlnav import sweep as sw

    with Staging() as st:
        if out is not None:
            sw.write_table(table, st.temp(out), out)
        if retry is not None:
            st.temp(retry).write_text(table.retry_csv(), encoding="utf-8")
        if plot_out is not None:
            from mitlnav.io.plot import figure_format
            from mitlnav.io.sweepmap import write_sweep_map

            # one dot per start: its least robustness over the repeats, marked if any run failed
            at, robustness, failed = table.per_start()
            write_sweep_map(
                w, at, robustness, failed, st.temp(plot_out), figure_format(plot_out), title=str(world)
            )
        if rrd_out is not None:
            from mitlnav.io.viewer import write_sweep

            at, robustness, failed = table.per_start()
            write_sweep(w, at, robustness, failed, st.temp(rrd_out), world.stem)


@main.command("monitor")
@click.argument("world", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--follow",
    "follow",
    type=click.Path(path_type=Path),
    help="Read FILE as it grows (as tail -f does) instead of standard input; a bag (.bag, .db3, .mcap) is replayed.",
)
@click.option(
    "--idle",
    type=float,
    default=None,
    metavar="SECONDS",
    help="With --follow: stop after SECONDS without new samples (default: run until interrupted).",
)
@click.option("--block", type=click.IntRange(1), default=16384, show_default=True, help="Samples per step.")
@_log_options
@click.option(
    "--json", "as_json", is_flag=True, help="One JSON object per line: decisions, then the verdict."
)
def monitor_cmd(
    world: Path,
    follow: Path | None,
    idle: float | None,
    block: int,
    time_col: str | None,
    position_cols: str | None,
    mode_col: str | None,
    time_scale: float | None,
    topic: str | None,
    tf: str | None,
    stamp: str | None,
    interpolation: str,
    as_json: bool,
) -> None:
    """Check a log while it is written: samples on standard input (CSV lines, header first) or --follow FILE.

    Each conjunct's verdict is printed the moment the samples decide it (satisfied or violated, when,
    and the robustness bound known then); at the end of the input (or on Ctrl-C) the verdict of the
    whole log, the same as `mitlnav check` gives on it (exit 0 satisfied, 1 violated/undecided).
    """
    from mitlnav import api
    from mitlnav.check.online import OnlineMonitor
    from mitlnav.io.follow import follow_lines

    if idle is not None and not (idle >= 0 and idle < float("inf")):  # NaN fails both comparisons
        raise MitlError(
            f"--idle {idle:g}: expected a finite number of seconds ≥ 0 (omit --idle to follow until interrupted)"
        )
    w = api.load_world(world)
    spec = api.spec_of_world(w)
    table = _table_options(time_col, position_cols, mode_col, time_scale)
    bag = _bag_options(follow, topic, tf, stamp, table)
    cols = _columns(time_col, position_cols, mode_col, time_scale) if bag is None else None
    monitor = OnlineMonitor(spec.formula, w, interpolation, block)  # type: ignore[arg-type]
    extras.fallback_note("logs")
    for text in monitor.unbounded_memory:
        _warn([f"{text}: no finite horizon to bound it, so the monitor keeps every sample for it"])

    def show(decisions: list[Any]) -> None:
        for d in decisions:
            if as_json:
                click.echo(json.dumps({"event": "decision", **d.to_json()}, ensure_ascii=False))
            else:
                click.echo(d.render())
        if decisions:
            sys.stdout.flush()

    where = str(follow) if follow is not None else "<stdin>"

    streams: list[Any] = []

    def header(stream: Any) -> None:
        streams.append(stream)
        if stream.lay.mode is None:  # no mode column: tasks cannot be observed (as check reads it)
            monitor.labelled = False

    try:
        if bag is not None:  # a recorded bag: its samples are replayed, block by block
            from mitlnav.io.bags import read_bag

            assert follow is not None
            log = read_bag(follow, w, bag)
            monitor.labelled = False
            monitor.origin = log.origin
            for i in range(0, log.t.shape[0], block):
                show(monitor.feed(log.t[i : i + block], log.x[i : i + block]))
        else:
            assert cols is not None
            for t, x, modes, idle_now in follow_lines(follow, cols, w, where, idle, header):
                monitor.origin = streams[0].first_stamp  # times relative to the first stamp
                show(monitor.feed(t, x, modes))
                if idle_now:
                    show(monitor.flush())
        show(monitor.flush())  # what the last samples decide, before the verdict of the whole log
    except KeyboardInterrupt:  # pragma: no cover - interactive
        click.echo("interrupted: the verdict of the samples so far", err=True)
    verdict = monitor.finish()
    if as_json:
        click.echo(json.dumps({"event": "verdict", **verdict.to_json()}, ensure_ascii=False))
    else:
        _warn(verdict.notes)
        click.echo(verdict.render())
    sys.exit(0 if verdict.satisfied else 1)


if __name__ == "__main__":  # pragma: no cover
    main()
