"""``lander solve PROBLEM [--method NAME] [--intervals N] [--json] [--out DIR]``.

Solve one catalogue problem with one method, print a summary (or one JSON object), and write
the trajectory (CSV and NPZ) and its figures (states and controls, one panel each, in their own
units) into DIR; progress goes to stderr. Exit code 0 when the solve succeeded, 1 when it
failed, 2 on bad arguments (unknown problem or method, a method not available here, a mesh
too large for memory, an unwritable DIR), always checked before solving.

Methods are the objects of the registry `crosscheck.registry.METHODS` (nothing here dispatches
on their names): the four transcriptions (a convex landing problem gets its tf and start from
LCVX), successive convexification ``scvx`` / ``ptr`` (from a straight line; single-phase
problems), ``lcvx``, ``riccati`` (the continuous closed loop, cost = the exact optimum), and
``shooting`` and ``collocation`` started from a Hermite-Simpson solution's recovered duals
(no hand-set costate; a mission by phases), and any method a user registered or installed.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from crosscheck.registry import INTERVALS as DEFAULT_INTERVALS
from crosscheck.registry import METHODS, MIN_INTERVALS, Role
from lander import catalogue
from lander.cli._guard import check_memory, nonnegative_int, positive_int
from lander.output import OutputDir, print_table
from ocp.errors import ProblemDefinitionError

# The solvers are imported by the method that runs, not by `lander --help` (the registry
# names them without importing them).

COMMAND = "solve"
HELP = "Solve one catalogue problem with one method and write its trajectory."
ORDER = 20

JSON_KEYS = (
    "problem",
    "method",
    "status",
    "success",
    "cost",
    "final_time",
    "iterations",
    "solve_time",
    "build_time",
)


def add_arguments(parser) -> None:
    parser.add_argument("problem", metavar="PROBLEM", help="catalogue name (see `lander list`)")
    parser.add_argument(
        "--method",
        default="hermite-simpson",
        choices=list(METHODS.names()),
        help="default: hermite-simpson",
    )
    parser.add_argument(
        "--intervals",
        type=positive_int,
        default=None,
        metavar="N",
        help="mesh intervals, honoured by every method: of a transcription and of the "
        f"Hermite-Simpson start of shooting / collocation (default {DEFAULT_INTERVALS}), of "
        "the LCVX SOCP (default: the problem's), the Riccati output grid (default 400). "
        f"A mesh needs N >= {MIN_INTERVALS} (its error is measured on N/2 intervals, at least "
        "2); the Riccati grid only samples the continuous sweep, so any N >= 1",
    )
    parser.add_argument(
        "--max-iter",
        type=nonnegative_int,
        default=None,
        metavar="K",
        help="IPOPT max_iter (default 3000, IpoptOptions'); for scvx / ptr the subproblems "
        "solved at most (default 200)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--out", metavar="DIR", help="write trajectory CSV/NPZ and a plot here")


def summary(name: str, method: str, result) -> dict:
    """The JSON summary of a result (keys `JSON_KEYS`)."""
    stats = result.stats
    final_time = getattr(result, "final_time", None)
    if final_time is None and result.trajectory is not None:
        final_time = result.trajectory.tf
    return {
        "problem": name,
        "method": method,
        "status": result.status.name,
        "success": bool(result.success),
        "cost": None if result.cost is None else float(result.cost),
        "final_time": None if final_time is None else float(final_time),
        "iterations": stats.iterations,
        "solve_time": float(stats.wall_time),
        "build_time": None if stats.build_time is None else float(stats.build_time),
    }


def _write(out: OutputDir, result, info: dict, problem) -> None:
    tr = result.trajectory
    if tr is None:
        return
    x_names = list(tr.state_names) or [f"x{i}" for i in range(tr.n_x)]
    u_names = list(tr.control_names) or [f"u{i}" for i in range(tr.n_u)]
    data = {**tr.to_dict(), "state_names": np.array(x_names), "control_names": np.array(u_names)}
    out.write("trajectory.npz", lambda p: np.savez(p, **data))
    table = np.column_stack([tr.t, tr.x.T, tr.u.T])
    header = ",".join(["t"] + x_names + u_names)
    out.write(
        "trajectory.csv",
        lambda p: np.savetxt(p, table, delimiter=",", header=header, comments=""),
    )
    out.write_text("summary.json", json.dumps(info, indent=1))
    # lazy: matplotlib, only when figures are written
    from lander.plots import controls_figure, states_figure

    # one panel per state and per control, each in its own unit (one shared unitless axis
    # flattened a 1000 m altitude and a 0.1 rad pitch into one picture)
    title = f"{info['problem']} by {info['method']}: {info['status']}, J = {info['cost']}"
    out.savefig(states_figure({info["method"]: tr}, f"{title}: states"), "states.png")
    out.savefig(
        controls_figure({info["method"]: tr}, f"{title}: controls", hold=False,
                        lower=getattr(problem, "control_lower", None),
                        upper=getattr(problem, "control_upper", None)),
        "controls.png",
    )  # fmt: skip


def _check_before_solving(problem, method, args) -> None:
    """Every user error a solve would hit late, raised now (exit 2 before any solve)."""
    if not isinstance(problem, method.accepts):
        accepted = " or ".join(t.__name__ for t in method.accepts)
        raise ProblemDefinitionError(
            "--method",
            f"a method that accepts a {type(problem).__name__} ({args.method} accepts "
            f"{accepted} only)",
            f"{args.method} for {args.problem}",
        )
    if args.intervals is not None and args.intervals < method.min_intervals:
        why = {
            Role.DIRECT: " (a mesh solution's error is measured against N/2 intervals, which "
            "must be at least 2)",
            Role.INDIRECT: " (it starts from a Hermite-Simpson solve on that mesh, whose error "
            "is measured against N/2 intervals)",
        }[method.role]
        raise ProblemDefinitionError(
            "--intervals", f"N >= {method.min_intervals} for {args.method}{why}", args.intervals
        )
    if args.max_iter is not None:
        try:
            method.options(max_iter=args.max_iter)
        except ProblemDefinitionError as err:
            raise ProblemDefinitionError("--max-iter", err.expected, err.received) from None
    check_memory("--intervals", method, problem, args.intervals)


def run(args) -> int:
    entry = catalogue.entry(args.problem)  # unknown names raise ProblemDefinitionError (exit 2)
    problem = entry.build()
    method = METHODS[args.method]
    _check_before_solving(problem, method, args)
    # The output folder is checked writable now, and written as one transaction at the end.
    out = OutputDir(args.out) if args.out else None
    print(f"lander solve: {entry.name} by {args.method} ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    # --max-iter: IPOPT's max_iter, or the subproblems of scvx / ptr (the method's options)
    options = None if args.max_iter is None else method.options(max_iter=args.max_iter)
    result = method.solve(problem, options=options, intervals=args.intervals)
    print(f"lander solve: {result.status.name} in {time.perf_counter() - start:.2f} s",
          file=sys.stderr, flush=True)  # fmt: skip
    info = summary(entry.name, args.method, result)
    if args.json:
        print(json.dumps(info))
    else:
        print_table(
            f"lander solve {entry.name} --method {args.method}",
            [
                "problem",
                "method",
                "status",
                "cost",
                "final time [s]",
                "iterations",
                "solve [s]",
                "build [s]",
            ],
            [
                [
                    info["problem"],
                    info["method"],
                    info["status"],
                    info["cost"] if info["cost"] is not None else "-",
                    info["final_time"] if info["final_time"] is not None else "-",
                    info["iterations"] if info["iterations"] is not None else "-",
                    info["solve_time"],
                    info["build_time"] if info["build_time"] is not None else "-",
                ]
            ],
            notes=[result.message],
        )
    if out is not None:
        with out:
            _write(out, result, info, problem)
        if not args.json:
            for path in out.written:
                print(f"  wrote {path}", file=sys.stdout)
    return 0 if result.success else 1
