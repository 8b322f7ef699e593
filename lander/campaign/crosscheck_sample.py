"""A crosscheck sample: a catalogue problem with its data dispersed, solved every way
(`lander.runner.crosscheck_problem`) and certified; the row holds the verdict and the
largest relative cost gap between methods.

The initial state of sample i is ``x0 * (1 + s * z)`` entrywise, ``z`` standard normal from
the campaign's sampling plan and ``s = crosscheck_relative_sigma``; entries that are zero stay
zero (a relative dispersion of a zero is zero). The ``[crosscheck]`` table (`CrosscheckSpec`)
disperses more of the problem's data, each with its own plan column after the initial state's
(a column exists only when its sigma is > 0, so a campaign without them keeps its samples):

- a landing problem (`PoweredDescentProblem`): Isp (``alpha / (1 + s_isp z)``, relative), wet
  mass (``m_wet + s_m z`` [kg], the dry mass kept), upper thrust bound
  (``rho2 (1 + s_T z)``, relative) and glide-slope half-angle (``gs + s_gs z`` [deg]);
- an `OptimalControlProblem`: its parameter values and its finite control bounds, relative per
  entry like the initial state.

A draw that leaves the problem's domain (a dry mass above the wet mass, a glide slope past
90 deg) is refused by the problem's own validation and becomes an ``ERROR`` row naming it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.special import ndtri

from lander.campaign.config import CampaignConfig, _bounds, data_dimensions, nominal_problem
from lander.campaign.sampling import sample_plan
from lander.runner import crosscheck_problem
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.problem import OptimalControlProblem

__all__ = ["crosscheck_row", "crosscheck_values", "data_dimensions", "dispersed_problem"]


def _nominal(problem) -> np.ndarray:
    if isinstance(problem, PoweredDescentProblem):
        return np.concatenate([problem.initial_position, problem.initial_velocity])
    if isinstance(problem, OptimalControlProblem):
        return np.asarray(problem.initial_state, float).ravel()
    raise ProblemDefinitionError(
        "campaign.problem", "a single-phase or landing problem for kind crosscheck", problem
    )


def crosscheck_values(config: CampaignConfig, n: int) -> list[dict]:
    """``{"sample": i, "scale_seed": seed, "initial_state": [...], <data>: ...}`` for samples
    0..n-1; ``<data>`` are the standard-normal draws ``z`` of `data_dimensions` (lists)."""
    problem = nominal_problem(config)
    x0 = _nominal(problem)
    dims = data_dimensions(config, problem)
    d = x0.size + sum(size for _, size in dims)
    U = np.clip(sample_plan(config.sampling, n, d, config.seed), 1e-12, 1 - 1e-12)
    Z = ndtri(U)
    X = x0 * (1.0 + config.crosscheck_relative_sigma * Z[:, : x0.size])
    rows = [
        {"sample": i, "scale_seed": config.seed, "initial_state": X[i].tolist()} for i in range(n)
    ]
    j = x0.size
    for name, size in dims:
        key = "z_" + name.removesuffix("_sigma")
        for i in range(n):
            rows[i][key] = Z[i, j : j + size].tolist()
        j += size
    return rows


def dispersed_problem(config: CampaignConfig, values: dict):
    """The campaign's problem with the sample's initial state and data."""
    problem = nominal_problem(config)
    spec = config.crosscheck
    x0 = np.asarray(values["initial_state"], float)

    def z(name):
        return np.asarray(values.get(f"z_{name}", [0.0]), float)

    if isinstance(problem, PoweredDescentProblem):
        veh = problem.vehicle
        vehicle = replace(
            veh,
            alpha=veh.alpha / (1.0 + spec.isp_sigma * z("isp")[0]),
            wet_mass=veh.wet_mass + spec.wet_mass_sigma * z("wet_mass")[0],
            thrust_max=veh.thrust_max * (1.0 + spec.thrust_max_sigma * z("thrust_max")[0]),
        )
        gs = problem.glide_slope_deg
        if gs is not None:
            gs = gs + spec.glide_slope_sigma * z("glide_slope")[0]
        return replace(
            problem,
            initial_position=x0[:3],
            initial_velocity=x0[3:6],
            vehicle=vehicle,
            glide_slope_deg=gs,
        )
    out = problem.with_initial_state(x0)
    changes = {}
    if "z_parameter" in values:
        pv = np.asarray(problem.parameter_values, float)
        changes["parameter_values"] = pv * (1.0 + spec.parameter_sigma * z("parameter"))
    if "z_control_bound" in values:
        b = _bounds(problem) * (1.0 + spec.control_bound_sigma * z("control_bound"))
        n_u = b.size // 2
        if problem.control_lower is not None:
            changes["control_lower"] = b[:n_u]
        if problem.control_upper is not None:
            changes["control_upper"] = b[n_u:]
    return replace(out, **changes) if changes else out


def crosscheck_row(config: CampaignConfig, values: dict) -> dict:
    """Run the crosscheck of one dispersed problem and flatten its report."""
    report = crosscheck_problem(
        config.problem,
        intervals=config.crosscheck_intervals,
        problem=dispersed_problem(config, values),
    )
    costs = [m.cost for m in report.methods.values() if m.success and m.cost is not None]
    gap = None
    if costs:
        gap = (max(costs) - min(costs)) / max(max(abs(c) for c in costs), 1e-12)
    worst = max((c.value / c.tolerance for c in report.checks if c.tolerance > 0), default=None)
    verdict = str(report.verdict)  # pass / fail / inconclusive (crosscheck.Verdict)
    worst_first = sorted(report.checks, key=lambda c: c.verdict != "fail")
    open_checks = [c.name for c in worst_first if c.verdict != "pass"]
    return {
        "status": verdict.upper(),
        "reason": verdict.upper() + (f":{open_checks[0]}" if open_checks else ""),
        "success": verdict == "pass",
        "verdict": verdict,
        "cost": costs[0] if costs else None,
        "cost_gap": gap,
        "max_violation": worst,
        "methods_failed": sum(not m.success for m in report.methods.values()),
        "solver_time": report.solve_time,
        "message": "; ".join(open_checks)[:500],
    }
