"""``lander land``: convex powered-descent guidance on the Mars examples (or a TOML variant).

::

    lander land [--problem min-fuel|min-error] [--config FILE.toml] [--hold foh|zoh]
                [--json] [--out DIR]

``--problem min-fuel`` is A&P 2007's example (``mars-min-fuel``); ``min-error`` is Blackmore et
al. 2010's (``mars-min-error``). A TOML file overrides any field of the problem by its name (SI
units, e1 up): ``name``, ``initial_position``, ``initial_velocity``, ``target``,
``glide_slope_deg``, ``pointing_deg``, ``max_speed``, ``final_time``, ``tf_bracket``,
``intervals``, ``objective``, and a ``[vehicle]`` table with ``gravity``, ``wet_mass``,
``dry_mass``, ``alpha``, ``thrust_min``, ``thrust_max``, ``planet_rate``. ``false`` disables an
optional field (``glide_slope_deg = false``). Unknown keys are an error naming them (exit 2).
"""

from __future__ import annotations

import json
import sys
import time
import tomllib
from dataclasses import fields, replace
from typing import TYPE_CHECKING

import numpy as np

from crosscheck.registry import METHODS
from lander import catalogue
from lander.cli._guard import check_memory
from lander.output import OutputDir, print_table
from ocp.errors import ProblemDefinitionError

if TYPE_CHECKING:
    from ocp.landing import PoweredDescentProblem

COMMAND = "land"
HELP = "Convex (lossless-convexification) landing guidance on the Mars examples."
ORDER = 40

PROBLEMS = {"min-fuel": "mars-min-fuel", "min-error": "mars-min-error"}
JSON_KEYS = (
    "problem",
    "status",
    "final_time",
    "fuel",
    "landing_error",
    "lossless_gap",
    "resimulation_miss",
    "solves",
    "solver_time",
    "total_time",
)
_OPTIONAL = {"glide_slope_deg", "pointing_deg", "max_speed", "final_time", "tf_bracket"}

# The TOML keys: (key, TOML type, unit, meaning). Shown by `lander land --help`.
CONFIG_KEYS = (
    ("name", "string", "-", "problem name shown in the title"),
    ("initial_position", "array of 3 floats", "m", "r0 (e1 up: altitude first)"),
    ("initial_velocity", "array of 3 floats", "m/s", "v0"),
    ("target", "array of 3 floats", "m", "landing target q"),
    ("glide_slope_deg", "float in (0, 90) or false", "deg", "glide-slope half-angle"),
    ("pointing_deg", "float in (0, 180) or false", "deg", "max thrust tilt from e1"),
    ("max_speed", "float > 0 or false", "m/s", "speed bound"),
    ("final_time", "float > 0 or false", "s", "fixed tf (false: search tf)"),
    ("tf_bracket", "array [lo, hi] or false", "s", "tf search bracket"),
    ("intervals", "integer >= 2", "-", "mesh intervals N"),
    ("objective", '"min-fuel" or "min-error"', "-", "P4, or P3 then P4"),
    ("vehicle.gravity", "array of 3 floats", "m/s^2", "gravity vector"),
    ("vehicle.wet_mass", "float > 0", "kg", "initial mass"),
    ("vehicle.dry_mass", "float in (0, wet_mass)", "kg", "dry mass"),
    ("vehicle.alpha", "float >= 0", "s/m", "mass flow per unit thrust"),
    ("vehicle.thrust_min", "float > 0", "N", "rho1"),
    ("vehicle.thrust_max", "float > thrust_min", "N", "rho2"),
    ("vehicle.planet_rate", "array of 3 floats", "rad/s", "planet angular velocity"),
)
EPILOG = (
    "TOML keys of --config (every key optional; [vehicle] is a table):\n"
    + "\n".join(f"  {k:<18} {t:<28} [{u}]  {m}" for k, t, u, m in CONFIG_KEYS)
    + '\nNumbers must be TOML numbers ("70" and true are refused); unknown keys are an error.'
)


def add_arguments(parser) -> None:
    parser.add_argument(
        "--problem", choices=sorted(PROBLEMS), default="min-fuel", help="which Mars example"
    )
    parser.add_argument("--config", metavar="FILE.toml", help="override problem fields")
    parser.add_argument("--hold", choices=("foh", "zoh"), default="foh", help="control hold")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--out", metavar="DIR", help="write figures into DIR")


def apply_config(problem: PoweredDescentProblem, config: dict) -> PoweredDescentProblem:
    """``problem`` with the fields named in ``config`` replaced (validated again).

    Raises `ProblemDefinitionError` naming every unknown key.
    """
    # lazy: CasADi (ocp.landing), not for `lander land --help`
    from ocp.landing import PoweredDescentProblem
    from ocp.models.point_mass import PointMassParameters

    top = {f.name for f in fields(PoweredDescentProblem)} - {"vehicle", "description"}
    veh_keys = {f.name for f in fields(PointMassParameters)}
    unknown = sorted(k for k in config if k not in top and k != "vehicle")
    vehicle_cfg = config.get("vehicle", {})
    if not isinstance(vehicle_cfg, dict):
        raise ProblemDefinitionError("config.vehicle", "a [vehicle] table", vehicle_cfg)
    unknown += sorted(f"vehicle.{k}" for k in vehicle_cfg if k not in veh_keys)
    if unknown:
        raise ProblemDefinitionError(
            "config",
            f"keys among {sorted(top | {'vehicle'})} and vehicle.{{{', '.join(sorted(veh_keys))}}}"
            f"; unknown key(s): {', '.join(unknown)}",
            unknown,
        )
    changes = {}
    for k, v in config.items():
        if k == "vehicle":
            continue
        if v is False and k in _OPTIONAL:
            v = None
        changes[k] = v
    if not config:
        raise ProblemDefinitionError("config", "at least one key to override", config)
    if vehicle_cfg:
        changes["vehicle"] = replace(problem.vehicle, **vehicle_cfg)
    return replace(problem, **changes)


def problem_from_config(which: str, config_path: str | None):
    """The problem of ``--problem which`` with ``--config`` applied, and the overridden fields.

    Makes every check that needs no solve (the TOML file, its keys and values, the memory the
    mesh needs); each failure is a `ProblemDefinitionError` naming the key.
    """
    problem = catalogue.get(PROBLEMS[which])
    changed: list[str] = []
    if config_path:
        config = read_config(config_path)
        problem = apply_config(problem, config)
        changed = overridden(config)
    check_memory("intervals", METHODS["lcvx"], problem, problem.intervals)
    return problem, changed


def read_config(path: str) -> dict:
    """The TOML table of ``path``; every failure a `ProblemDefinitionError` on ``--config``."""
    try:
        with open(path, "rb") as fh:
            config = tomllib.load(fh)
    except OSError as err:
        raise ProblemDefinitionError(
            "--config", "a readable TOML file", f"{path}: {err.strerror or err}"
        ) from None
    except UnicodeDecodeError:
        raise ProblemDefinitionError("--config", "a UTF-8 TOML text file", path) from None
    except tomllib.TOMLDecodeError as err:
        raise ProblemDefinitionError("--config", "valid TOML", f"{path}: {err}") from None
    if not config:
        raise ProblemDefinitionError(
            "--config", "at least one key to override (see lander land --help)", "an empty file"
        )
    return config


def overridden(config: dict) -> list[str]:
    """The dotted names of the fields a config overrides, in file order."""
    keys = [k for k in config if k != "vehicle"]
    return keys + [f"vehicle.{k}" for k in config.get("vehicle", {})]


def _progress(msg: str) -> None:
    print(f"lander land: {msg}", file=sys.stderr, flush=True)


def run(args) -> int:
    # lazy: CVXPY and SciPy, loaded by the first solve, not by --help
    from guidance.convex.lcvx.resimulation import resimulate
    from guidance.convex.lcvx.solver import ConvexLandingGuidance

    problem, changed = problem_from_config(args.problem, args.config)
    # The output folder is checked writable now, before any solve.
    out_dir = OutputDir(args.out) if args.out else None
    t0 = time.perf_counter()
    _progress(f"building the SOCPs for {problem.name} ({problem.intervals} intervals)")
    guidance = ConvexLandingGuidance(problem, hold=args.hold)
    if problem.final_time is None:
        lo, hi = problem.bracket
        if lo < hi:
            _progress(f"searching tf in [{lo:.4g}, {hi:.4g}] s")
    result = guidance.solve()
    miss = None
    if result.trajectory is not None:
        _progress("re-simulating the thrust command through the nonlinear dynamics")
        miss = resimulate(problem, result.trajectory, hold=args.hold).position_miss
    total = time.perf_counter() - t0
    out = {
        "problem": problem.name,
        "status": result.status.name,
        "final_time": result.final_time,
        "fuel": result.fuel,
        "landing_error": result.landing_error,
        "lossless_gap": result.lossless_gap,
        "resimulation_miss": miss,
        "solves": result.solves,
        "solver_time": result.stats.extra.get("solver_time_total"),
        "total_time": total,
    }
    if out_dir is not None:
        with out_dir:
            _figures(out_dir, problem, guidance, result)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        fmt = lambda v, unit="": "-" if v is None else f"{v:.6g}{unit}"  # noqa: E731
        rows: list[list] = [
            ["status", result.status.name],
            ["stage", result.stage],
            ["final time", fmt(result.final_time, " s")],
            ["fuel", fmt(result.fuel, " kg")],
            ["landing error", fmt(result.landing_error, " m")],
            ["lossless gap", fmt(result.lossless_gap)],
            ["re-simulation miss", fmt(miss, " m")],
            ["SOCP solves", result.solves],
            ["Clarabel time", fmt(out["solver_time"], " s")],
            ["total time", fmt(total, " s")],
        ]
        if result.p3 is not None:
            rows.insert(5, ["P3 landing error", fmt(result.p3.landing_error, " m")])
        notes = [result.message] if not result.success else []
        title = f"lander land: {problem.name} ({args.hold})"
        if changed:
            title += f", overridden by {args.config}: {', '.join(changed)}"
        print_table(title, ["quantity", "value"], rows, notes)
    return 0 if result.success else 1


def _figures(out: OutputDir, problem, guidance, result) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    veh = problem.vehicle
    traj = result.trajectory
    if traj is not None:
        r = traj.x[0:3]
        apex = r[:, -1:]
        horiz = np.linalg.norm(r[1:3] - apex[1:3], axis=0)
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
        ax1.plot(horiz, r[0] - apex[0], "o-", ms=2, label="trajectory")
        if problem.glide_slope_deg is not None:
            hmax = max(horiz.max(), 1.0) * 1.05
            cot = 1.0 / np.tan(np.deg2rad(problem.glide_slope_deg))
            ax1.fill_between([0, hmax], [0, 0], [0, cot * hmax], color="r", alpha=0.15)
            ax1.plot([0, hmax], [0, cot * hmax], "r--", label="glide-slope cone")
        ax1.set(
            xlabel="horizontal distance from landing point [m]",
            ylabel="altitude above landing point [m]",
            title="side view",
        )
        ax1.legend()
        ax2.plot(r[2], r[1], "o-", ms=2)
        ax2.plot([problem.target[2]], [problem.target[1]], "k*", ms=10, label="target")
        ax2.set(xlabel="r_3 [m]", ylabel="r_2 [m]", title="ground track")
        ax2.legend()
        out.savefig(fig, "trajectory.png")

        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(traj.t, np.linalg.norm(traj.u, axis=0), label="||T||")
        ax.axhline(veh.thrust_min, color="r", ls="--", label="rho1")
        ax.axhline(veh.thrust_max, color="r", ls=":", label="rho2")
        ax.set(xlabel="t [s]", ylabel="thrust [N]", title="thrust magnitude and its bounds")
        ax.legend()
        out.savefig(fig, "thrust.png")

        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(traj.t, traj.x[6], label="m")
        ax.axhline(veh.dry_mass, color="r", ls="--", label="m_dry")
        ax.set(xlabel="t [s]", ylabel="mass [kg]", title="mass")
        ax.legend()
        out.savefig(fig, "mass.png")

    lo, hi = problem.bracket
    if not lo < hi:  # no tf can land (too little propellant): nothing to sweep
        return
    _progress("sweeping the optimal fuel against tf")
    # lazy: CVXPY, only when the fuel sweep is drawn
    from guidance.convex.lcvx.solver import ConvexLandingGuidance

    grid = np.linspace(lo, hi, 48)[1:-1]
    if result.final_time is not None:
        grid = np.sort(np.concatenate([grid, result.final_time + np.linspace(-6, 6, 25)]))
        grid = grid[(grid > lo) & (grid < hi)]
    fuel_problem = (
        problem if problem.objective == "min-fuel" else replace(problem, objective="min-fuel")
    )
    sweeper = guidance if fuel_problem is problem else ConvexLandingGuidance(fuel_problem)
    pts = [(t, sweeper.solve(float(t)).fuel) for t in grid]
    pts = [(t, f) for t, f in pts if f is not None]
    fig, ax = plt.subplots(figsize=(6, 4))
    if pts:
        ts, fs = zip(*pts)
        ax.plot(ts, fs, "o-", ms=3, label="P4 optimum at fixed tf")
    if result.fuel is not None:
        ax.plot([result.final_time], [result.fuel], "r*", ms=12, label="chosen tf")
    ax.set(
        xlabel="tf [s]",
        ylabel="fuel [kg]",
        title="optimal fuel against tf (infeasible tf not drawn)",
    )
    ax.legend()
    out.savefig(fig, "fuel_vs_tf.png")
    for path in out.written:
        _progress(f"wrote {path}")
