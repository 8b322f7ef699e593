"""``lander solve PROBLEM [--method NAME] [--intervals N] [--json] [--out DIR]``.

Solve one catalogue problem with one method, print a summary (or one JSON object), and write
the trajectory (CSV and NPZ) and its figures (states and controls, one panel each, in their own
units) into DIR; progress goes to stderr. Exit code 0 when the solve succeeded, 1 when it
failed, 2 on bad arguments (unknown problem or method, a method not available here, a mesh
too large for memory, an unwritable DIR), always checked before solving.

Methods are a table name -> solver (`SOLVERS`): ``riccati`` (the continuous closed loop,
cost = the exact optimum), ``shooting`` and ``collocation`` started from a Hermite-Simpson
solution's recovered duals (no hand-set costate; a mission by phases), the four
transcriptions (a convex landing problem gets its tf and start from LCVX), ``lcvx``, and
successive convexification ``scvx`` / ``ptr`` (from a straight line; single-phase problems).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import numpy as np

from crosscheck.measure import MIN_INTERVALS
from lander import catalogue
from lander.cli._guard import (
    BYTES_PER_INTERVAL,
    check_nlp_memory,
    nonnegative_int,
    positive_int,
)
from lander.output import OutputDir, print_table
from ocp.errors import ProblemDefinitionError

# The solvers are imported by the method that runs, not by `lander --help`.

COMMAND = "solve"
HELP = "Solve one catalogue problem with one method and write its trajectory."
ORDER = 20

DEFAULT_INTERVALS = 100  # of a transcription (and of the start of shooting / collocation)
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


def _intervals(args) -> int:
    return DEFAULT_INTERVALS if args.intervals is None else args.intervals


def _direct(method: str) -> Callable:
    def solve(problem, args):
        import guidance.direct as direct
        from guidance.direct import IpoptOptions, solve_direct
        from ocp.landing import PoweredDescentProblem

        method_class = getattr(direct, method)
        options = IpoptOptions() if args.max_iter is None else IpoptOptions(max_iter=args.max_iter)
        guess = None
        if isinstance(problem, PoweredDescentProblem):  # tf and the start from the SOCP
            from guidance.convex.lcvx import solve_lcvx

            convex = solve_lcvx(problem)
            if not convex.success:
                return convex
            problem, guess = problem.to_ocp(convex.final_time), convex.trajectory
        return solve_direct(problem, method_class(_intervals(args)), options=options,
                            initial_guess=guess)  # fmt: skip

    return solve


def _riccati(problem, args):
    from indirect.riccati import solve_riccati

    # the continuous closed loop: its cost is the exact LQ optimum V(0, x0); --intervals N
    # samples it on N + 1 uniform instants (default: the sweep's 400 intervals)
    grid = None
    if args.intervals is not None:
        grid = np.linspace(0.0, problem.final_time.tf, args.intervals + 1)
    return solve_riccati(problem, hold=False, t_grid=grid)


def _indirect(name: str) -> Callable:
    """Shooting or collocation, started from a Hermite-Simpson solution's recovered duals.

    No costate is guessed by hand: the start (costate, nu, tf, singular channels) comes from
    the NLP multipliers, as in ``lander crosscheck``.
    """

    def solve(problem, args):
        from crosscheck.pipeline import direct_run, indirect_from_direct
        from guidance.direct import HermiteSimpson, solve_direct
        from indirect.mission import PhaseSetup, solve_mission
        from indirect.pmp import PMPSystem
        from ocp.problem import MultiPhaseProblem

        if isinstance(problem, MultiPhaseProblem):
            if name != "shooting":
                raise ProblemDefinitionError(
                    "--method", "shooting for a multi-phase problem", args.method
                )
            start = solve_direct(problem, HermiteSimpson(_intervals(args)))
            if not start.success:
                return start
            options = []
            for k, (phase, res) in enumerate(zip(problem.phases, start.phases)):
                x0 = (
                    problem.phases[0].initial_state
                    if k == 0
                    else start.phases[k - 1].trajectory.x[:, -1]
                )
                phase = phase.with_initial_state(x0)
                run = direct_run(phase, res, "hermite-simpson")
                tr = run.trajectory
                singular = PMPSystem(phase).singular_channels(tr.t, tr.x, tr.costate, tol=1e-6)
                options.append(PhaseSetup(
                    initial_costate=tr.costate[:, 0], nu=run.nu, tf=run.final_time,
                    singular_controls={ch: float(np.median(tr.u[ch])) for ch in singular} or None,
                ))  # fmt: skip
            return solve_mission(problem, phases=options)
        kind = "nonlinear" if name == "collocation" else "shooting"
        res = solve_direct(problem, HermiteSimpson(_intervals(args)))
        if not res.success:
            return res
        run, _ = indirect_from_direct(problem, kind, direct_run(problem, res, "hermite-simpson"))
        return run.result

    return solve


def _lcvx(problem, args):
    from dataclasses import replace

    from guidance.convex.lcvx import solve_lcvx
    from ocp.landing import PoweredDescentProblem

    if not isinstance(problem, PoweredDescentProblem):
        raise ProblemDefinitionError(
            "--method",
            "a method other than lcvx for this problem (lcvx solves only the convex landing "
            "problems mars-min-fuel and mars-min-error)",
            f"lcvx for {args.problem}",
        )
    if args.intervals is not None:  # default: the catalogue problem's own mesh
        problem = replace(problem, intervals=args.intervals)
    return solve_lcvx(problem)


def _scp(algorithm: str) -> Callable:
    """SCvx or PTR (`guidance.convex.SuccessiveConvexification`, FOH) on ``--intervals``.

    Started from the straight line (`guidance.convex.straight_line_guess`), a free final time
    scanned first as in ``lander crosscheck`` (`crosscheck.pipeline.SCP_TF_SCAN`); a convex
    landing problem goes through `to_ocp` at LCVX's tf, started from the LCVX trajectory, as
    the transcriptions do. ``--max-iter`` bounds the subproblems (default 200).
    """

    def solve(problem, args):
        from crosscheck.pipeline import SCP_MAX_ITERATIONS, SCP_TF_SCAN
        from guidance.convex.scp import SuccessiveConvexification
        from guidance.convex.scp_result import PTROptions, SCvxOptions
        from ocp.landing import PoweredDescentProblem

        limit = SCP_MAX_ITERATIONS if args.max_iter is None else args.max_iter
        options = (SCvxOptions if algorithm == "scvx" else PTROptions)(
            intervals=_intervals(args), max_iterations=limit, tf_scan=SCP_TF_SCAN
        )
        guess = None
        if isinstance(problem, PoweredDescentProblem):
            from guidance.convex.lcvx import solve_lcvx

            convex = solve_lcvx(problem)
            if not convex.success:
                return convex
            problem, guess = problem.to_ocp(convex.final_time), convex.trajectory
        return SuccessiveConvexification(problem, options=options).solve(guess)

    return solve


# method name -> solve(problem, args) -> result
SOLVERS: dict[str, Callable] = {
    "riccati": _riccati,
    "shooting": _indirect("shooting"),
    "collocation": _indirect("collocation"),
    "trapezoidal": _direct("Trapezoidal"),
    "hermite-simpson": _direct("HermiteSimpson"),
    "radau": _direct("Radau"),
    "multiple-shooting": _direct("DirectMultipleShooting"),
    "lcvx": _lcvx,
    "scvx": _scp("scvx"),
    "ptr": _scp("ptr"),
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


def _check_before_solving(problem, args) -> None:
    """Every user error a solve would hit late, raised now (exit 2 before any solve)."""
    from ocp.landing import PoweredDescentProblem
    from ocp.problem import MultiPhaseProblem

    if args.method == "lcvx" and not isinstance(problem, PoweredDescentProblem):
        _lcvx(problem, args)  # raises the one-line error
    if args.method == "riccati":
        return  # the Riccati sweep has no mesh: --intervals only samples its output
    if args.intervals is not None and args.intervals < MIN_INTERVALS:
        raise ProblemDefinitionError(
            "--intervals",
            f"N >= {MIN_INTERVALS} for {args.method} (a mesh solution's error is measured "
            "against N/2 intervals, which must be at least 2"
            + (
                "; it starts from a Hermite-Simpson solve on that mesh)"
                if args.method in ("shooting", "collocation")
                else ")"
            ),
            args.intervals,
        )
    if args.method in ("scvx", "ptr"):
        if isinstance(problem, MultiPhaseProblem):
            raise ProblemDefinitionError(
                "--method",
                f"a single-phase problem for {args.method} (a mission's phases: "
                f"lander crosscheck {args.problem} --method {args.method})",
                f"{args.method} for the multi-phase {args.problem}",
            )
        if args.max_iter == 0:
            raise ProblemDefinitionError("--max-iter", f"K >= 1 for {args.method}", 0)
    phases = problem.phases if isinstance(problem, MultiPhaseProblem) else (problem,)
    if isinstance(problem, PoweredDescentProblem):
        n_x, n_u = 7, 3
    else:
        n_x, n_u = max(p.n_x for p in phases), max(p.n_u for p in phases)
    # Indirect methods start from a Hermite-Simpson solution on the same mesh.
    direct = args.method if args.method in BYTES_PER_INTERVAL else "hermite-simpson"
    check_nlp_memory("--intervals", direct, _intervals(args) * len(phases), n_x, n_u)


def run(args) -> int:
    entry = catalogue.entry(args.problem)  # unknown names raise ProblemDefinitionError (exit 2)
    problem = entry.build()
    _check_before_solving(problem, args)
    # The output folder is checked writable now, and written as one transaction at the end.
    out = OutputDir(args.out) if args.out else None
    print(f"lander solve: {entry.name} by {args.method} ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    result = SOLVERS[args.method](problem, args)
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
