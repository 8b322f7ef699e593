"""``lander solve PROBLEM [--method NAME] [--intervals N] [--json] [--out DIR]``.

Solve one catalogue problem with one method, print a summary (or one JSON object), and write
the trajectory (CSV and NPZ) and a plot into DIR. Exit code 0 when the solve succeeded, 1 when
it failed, 2 on bad arguments (unknown problem or method, a method not available here).

Methods are a table name -> solver (`SOLVERS`); the indirect entries dispatch to
``indirect.solve_riccati``, ``indirect.solve_shooting`` and ``indirect.solve_collocation``
when those are importable, and ``lcvx`` to the convex solver once it is wired.
"""

from __future__ import annotations

import importlib
import json
import sys
from collections.abc import Callable

import numpy as np

from crosscheck import catalogue
from crosscheck.output import OutputDir, print_table
from guidance.direct import (
    HermiteSimpson,
    IpoptOptions,
    MultipleShooting,
    Radau,
    Trapezoidal,
    solve_direct,
)
from ocp.errors import ProblemDefinitionError

COMMAND = "solve"
HELP = "solve one catalogue problem with one method and write its trajectory"
ORDER = 20

DEFAULT_INTERVALS = 100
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


def _direct(method_class) -> Callable:
    def solve(problem, args):
        options = IpoptOptions() if args.max_iter is None else IpoptOptions(max_iter=args.max_iter)
        return solve_direct(problem, method_class(args.intervals), options=options)

    return solve


def _indirect(name: str) -> Callable:
    def solve(problem, args):
        try:
            fun = getattr(importlib.import_module("indirect"), name)
        except (ImportError, AttributeError):
            raise ProblemDefinitionError(
                "--method",
                f"a method available in this build (indirect.{name} is not)",
                args.method,
            ) from None
        return fun(problem)

    return solve


def _unavailable(what: str) -> Callable:
    def solve(problem, args):
        raise ProblemDefinitionError(
            "--method", f"a method available in this build ({what})", args.method
        )

    return solve


# method name -> solve(problem, args) -> result. The lead wires `lcvx` (and any indirect
# signature differences) here at merge time.
SOLVERS: dict[str, Callable] = {
    "riccati": _indirect("solve_riccati"),
    "shooting": _indirect("solve_shooting"),
    "collocation": _indirect("solve_collocation"),
    "trapezoidal": _direct(Trapezoidal),
    "hermite-simpson": _direct(HermiteSimpson),
    "radau": _direct(Radau),
    "multiple-shooting": _direct(MultipleShooting),
    "lcvx": _unavailable("the convex solver is not wired yet"),
}


def add_arguments(parser) -> None:
    parser.add_argument("problem", metavar="PROBLEM", help="catalogue name (see `lander list`)")
    parser.add_argument(
        "--method",
        default="hermite-simpson",
        choices=list(SOLVERS),
        help="default: hermite-simpson",
    )
    parser.add_argument(
        "--intervals",
        type=int,
        default=DEFAULT_INTERVALS,
        metavar="N",
        help=f"mesh intervals of a direct method (default {DEFAULT_INTERVALS})",
    )
    parser.add_argument("--max-iter", type=int, default=None, metavar="K", help="IPOPT max_iter")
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


def _write(out: OutputDir, result, info: dict) -> None:
    tr = result.trajectory
    if tr is None:
        return
    x_names = list(tr.state_names) or [f"x{i}" for i in range(tr.n_x)]
    u_names = list(tr.control_names) or [f"u{i}" for i in range(tr.n_u)]
    data = {**tr.to_dict(), "state_names": np.array(x_names), "control_names": np.array(u_names)}
    np.savez(out.target("trajectory.npz"), **data)
    table = np.column_stack([tr.t, tr.x.T, tr.u.T])
    np.savetxt(
        out.target("trajectory.csv"),
        table,
        delimiter=",",
        header=",".join(["t"] + x_names + u_names),
        comments="",
    )
    out.target("summary.json").write_text(json.dumps(info, indent=1))
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, (ax_x, ax_u) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for row, label in zip(tr.x, x_names):
        ax_x.plot(tr.t, row, label=label)
    for row, label in zip(tr.u, u_names):
        ax_u.plot(tr.t, row, label=label)
    ax_x.set_ylabel("state")
    ax_u.set_ylabel("control")
    ax_u.set_xlabel("t [s]")
    ax_x.legend(ncol=4, fontsize="small")
    ax_u.legend(fontsize="small")
    ax_x.set_title(f"{info['problem']} by {info['method']}: {info['status']}, J = {info['cost']}")
    out.savefig(fig, "trajectory.png")


def run(args) -> int:
    entry = catalogue.entry(args.problem)  # unknown names raise ProblemDefinitionError (exit 2)
    if args.intervals < 1:
        raise ProblemDefinitionError("--intervals", "an integer >= 1", args.intervals)
    problem = entry.build()
    result = SOLVERS[args.method](problem, args)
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
    if args.out:
        out = OutputDir(args.out)
        _write(out, result, info)
        if not args.json:
            for path in out.written:
                print(f"  wrote {path}", file=sys.stdout)
    return 0 if result.success else 1
