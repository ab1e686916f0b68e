"""The ``mitlnav`` command line: a thin shell over :mod:`mitlnav.api`.

Responsibility: read arguments, call one API function, print. Exit codes (DESIGN.md): 0 ok or
satisfied, 1 violated (or undecided), 2 bad input. Every :class:`~mitlnav.errors.MitlError` is
printed as ``error: …`` on stderr with exit code 2; anything else is a bug and keeps its traceback.
Files the user already has are never overwritten without ``--force``.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Any, TypeVar

import click

from mitlnav import __version__
from mitlnav.errors import MitlError

F = TypeVar("F", bound=Callable[..., Any])


def _fail(message: str) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(2)


def _user_errors(fn: F) -> F:
    """Turn a MitlError into ``error: …`` and exit code 2 (never a traceback)."""

    @wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except MitlError as e:
            _fail(e.render())
        except KeyboardInterrupt:  # pragma: no cover - interactive
            click.echo("interrupted", err=True)
            sys.exit(130)

    return wrapper  # type: ignore[return-value]


def _output(path: Path | None, force: bool, inputs: tuple[Path, ...] = ()) -> None:
    """Refuse to overwrite an existing file (or an input) without --force."""
    if path is None:
        return
    for p in inputs:
        try:
            if p.exists() and path.resolve() == p.resolve():
                _fail(f"{path}: refusing to overwrite an input file")
        except OSError:
            pass
    if path.exists() and not force:
        _fail(f"{path}: file exists; pass --force to overwrite it")
    if path.exists() and path.is_dir():
        _fail(f"{path}: is a directory")
    parent = path.parent
    if not parent.exists():
        _fail(f"{path}: folder {parent} does not exist")


def _write(path: Path, text: str) -> None:
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as e:
        _fail(f"{path}: cannot write: {e.strerror or e}")


def _warn(lines: tuple[str, ...] | list[str]) -> None:
    for w in lines:
        click.echo(f"warning: {w}", err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mitlnav")
def main() -> None:
    """Plan, simulate and check robot missions written in MITL.

    \b
    mitlnav compile SPEC.mitl            decompose and build the hybrid automaton
    mitlnav simulate WORLD.yaml          run the plan in a world and check the run
    mitlnav check WORLD.yaml TRAJ.csv    check any trajectory against the world's spec

    Exit codes: 0 ok / satisfied, 1 violated or undecided, 2 bad input.
    """


@main.command("compile")
@click.argument("spec", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--world",
    "-w",
    type=click.Path(path_type=Path, dir_okay=False),
    help="World file: names, obstacles, preflight.",
)
@click.option(
    "--format", "fmt", type=click.Choice(["text", "json", "dot"]), default="text", show_default=True
)
@click.option(
    "-o", "--output", type=click.Path(path_type=Path, dir_okay=False), help="Write here instead of stdout."
)
@click.option("--force", is_flag=True, help="Overwrite an existing output file.")
@_user_errors
def compile_cmd(spec: Path, world: Path | None, fmt: str, output: Path | None, force: bool) -> None:
    """Parse SPEC, decompose it (eqs. 33, 35), schedule it and print the hybrid automaton."""
    from mitlnav import api
    from mitlnav.io import export

    _output(output, force, (spec, *((world,) if world else ())))
    s = api.read_spec(spec)
    w = api.load_world(world) if world else None
    p = api.plan(s, w)
    _warn(p.warnings)
    if fmt == "text":
        text = export.to_text(
            p.automaton,
            title=f"{spec}: {len(p.schedule.visits)} visit(s), {p.automaton.graph.number_of_nodes()} modes",
        )
    elif fmt == "json":
        text = export.to_json(p.automaton) + "\n"
    else:
        text = export.to_dot(p.automaton, name=spec.stem)
    if output:
        _write(output, text)
        click.echo(f"wrote {output}", err=True)
    else:
        click.echo(text, nl=False)


def _finite(v: float) -> float | str:
    return v if math.isfinite(v) else ("inf" if v > 0 else "-inf")


@main.command("simulate")
@click.argument("world", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--trajectory",
    "-t",
    "traj_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the trajectory CSV.",
)
@click.option(
    "--plot",
    "plot_out",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Write the figures (PNG): FILE and FILE's -distance twin.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@_user_errors
def simulate_cmd(
    world: Path, traj_out: Path | None, plot_out: Path | None, as_json: bool, force: bool
) -> None:
    """Plan the world's spec, simulate it in the world and check the run (exit 0 satisfied, 1 violated)."""
    from mitlnav import api

    _output(traj_out, force, (world,))
    _output(plot_out, force, (world,))
    w = api.load_world(world)
    spec = api.spec_of_world(w)
    p = api.plan(spec, w)
    _warn(p.warnings)
    r = api.run(p, w)
    _warn(r.notes)
    verdict = api.check(spec, r.trajectory, w)
    if traj_out:
        from mitlnav.io.trajio import write_csv

        write_csv(r.trajectory, traj_out)
    plots: list[Path] = []
    if plot_out:
        from mitlnav.io.plot import plot_run

        plots = plot_run(w, p.automaton, r, plot_out, force=force)
    if as_json:
        out = verdict.to_json()
        out.update(
            {
                "outcome": r.outcome,
                "reason": r.reason,
                "events": r.events,
                "modes": [
                    {"name": m.name, "start": m.start, "end": m.end, "event": m.event, "exit": m.exit}
                    for m in r.modes
                ],
                "min_clearance": _finite(r.min_clearance),
                "nearest_obstacle": r.nearest_obstacle,
                "peak_speed": r.peak_speed,
                "rhs_evaluations": r.rhs_evaluations,
                "warnings": list(p.warnings) + list(r.notes),
            }
        )
        click.echo(json.dumps(out, indent=2, ensure_ascii=False))
    else:
        click.echo(
            f"{world}: simulated to T = {r.trajectory.duration:g} s ({len(r.trajectory.t)} samples, "
            f"{r.rhs_evaluations} right-hand-side evaluations, {r.wall_time:.2f} s)"
        )
        click.echo("")
        click.echo("  mode        start      end        event")
        for m in r.modes:
            ev = f"{m.event.replace('tau', 'τ')} = {r.events[m.event]:.4f}" if m.event else ""
            click.echo(f"  {m.name:<10}  {m.start:9.4f}  {m.end:9.4f}  {ev:<16} {m.exit}")
        click.echo("")
        click.echo(f"  outcome: {r.outcome} ({r.reason})")
        cl = f"{r.min_clearance:.4g}" + (f" (to {r.nearest_obstacle})" if r.nearest_obstacle else "")
        click.echo(f"  minimum clearance to obstacles: {cl}")
        click.echo(f"  peak speed: {r.peak_speed:.4g}")
        click.echo("")
        click.echo(verdict.render())
        for f in (traj_out, *plots):
            if f:
                click.echo(f"wrote {f}", err=True)
    sys.exit(0 if verdict.satisfied else 1)


@main.command("check")
@click.argument("world", type=click.Path(path_type=Path, dir_okay=False))
@click.argument("trajectory", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@_user_errors
def check_cmd(world: Path, trajectory: Path, as_json: bool) -> None:
    """Check TRAJECTORY (CSV: t,x1,…,xn,mode) against WORLD's spec (exit 0 satisfied, 1 violated/undecided)."""
    from mitlnav import api
    from mitlnav.io.trajio import read_csv

    w = api.load_world(world)
    spec = api.spec_of_world(w)
    traj = read_csv(trajectory, w)
    verdict = api.check(spec, traj, w)
    if as_json:
        click.echo(json.dumps(verdict.to_json(), indent=2, ensure_ascii=False))
    else:
        click.echo(verdict.render())
    sys.exit(0 if verdict.satisfied else 1)


if __name__ == "__main__":  # pragma: no cover
    main()
