"""What a worker runs: one sample in, one flat row out (plain data both ways).

The guidance of a closed-loop campaign is built once per worker process (`_landing`, keyed by
the campaign fingerprint) and flown for every sample that process receives: the DPP problem
is canonicalised once, not once per sample. Any exception inside a sample becomes a row with
``status = "ERROR"`` and its message, so one bad sample never stops a campaign; a worker that
dies is Dask's to retry.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from dataclasses import fields, replace

import numpy as np

from guidance.convex.closed_loop.landing import ClosedLoopLanding, ClosedLoopOptions
from lander.campaign.config import CampaignConfig, config_from_dict, nominal_problem
from lander.campaign.sampling import dispersion
from ocp.landing import PoweredDescentProblem

__all__ = ["FAN_POINTS", "prime_worker", "run_sample"]

#: Points of the resampled truth trajectory kept per sample (for the fan and envelope plots).
FAN_POINTS = 41
_CACHE: dict[tuple[str, float], ClosedLoopLanding] = {}


def _landing(config: CampaignConfig) -> ClosedLoopLanding:
    # the touchdown limit is not in the fingerprint (it classifies, the samples are the same)
    key = (config.fingerprint(), config.guidance.max_touchdown_speed)
    if key not in _CACHE:
        problem = nominal_problem(config)
        if not isinstance(problem, PoweredDescentProblem):
            raise TypeError(f"{config.problem} is not a landing problem (kind closed-loop)")
        g = config.guidance
        problem = replace(problem, intervals=g.intervals)
        # every [guidance] key but `intervals` (the problem's) is a ClosedLoopOptions field
        opts = ClosedLoopOptions(
            **{f.name: getattr(g, f.name) for f in fields(g) if f.name != "intervals"}
        )
        _CACHE.clear()
        _CACHE[key] = ClosedLoopLanding(problem, opts)
    return _CACHE[key]


def _resampled(traj) -> dict[str, list[float]]:
    t = traj.t
    keep = np.append(np.diff(t) > 0, True)  # the last sample of a repeated instant
    t, x, u = t[keep], traj.x[:, keep], traj.u[:, keep]
    grid = np.linspace(t[0], t[-1], FAN_POINTS)
    out = {"traj_t": grid.tolist()}
    for i in range(3):
        out[f"traj_r{i + 1}"] = np.interp(grid, t, x[i]).tolist()
    out["traj_thrust"] = np.interp(grid, t, np.linalg.norm(u, axis=0)).tolist()
    return out


def _closed_loop(config: CampaignConfig, values: dict) -> dict:
    landing = _landing(config)
    res = landing.fly(dispersion(values, config.dispersions))
    row = {
        "status": res.status.name,
        "reason": res.status.name,
        "success": res.success,
        "landing_error": res.landing_error,
        "touchdown_speed": res.touchdown_speed,
        "fuel": res.fuel,
        "planned_fuel": res.first_plan.fuel if res.first_plan is not None else None,
        "final_time": res.final_time,
        "max_violation": res.max_violation,
        "replans": len(res.plans),
        "fallbacks": res.fallbacks,
        "margin_releases": res.margin_releases,
        "socp_solves": res.socp_solves,
        "solver_time": res.solver_time,
        "message": res.message[:500],
    }
    row.update(_resampled(res.trajectory))
    return row


def _crosscheck(config: CampaignConfig, values: dict) -> dict:
    # lazy: the crosscheck stack (lander.runner, every solver), not on closed-loop workers
    from lander.campaign.crosscheck_sample import crosscheck_row

    return crosscheck_row(config, values)


def prime_worker(config_dict: dict) -> bool:
    """Build this process's guidance for the campaign now (``client.run(prime_worker, cfg)``
    before timing, so a benchmark measures flights, not the one-off build)."""
    config = config_from_dict(config_dict)
    if config.kind == "closed-loop":
        _landing(config)
    return True


def run_sample(config_dict: dict, values: dict) -> dict:
    """Run sample ``values["sample"]`` of the campaign ``config_dict`` and return its row."""
    t0 = time.perf_counter()
    config = config_from_dict(config_dict)
    row = dict(values)
    try:
        out = _closed_loop(config, values) if config.kind == "closed-loop" else None
        if out is None:
            out = _crosscheck(config, values)
    except Exception as err:  # noqa: BLE001 - one failing sample is data, not a crash
        out = {
            "status": "ERROR",
            "reason": f"ERROR:{type(err).__name__}",
            "success": False,
            "message": "".join(traceback.format_exception_only(err)).strip()[:500],
        }
    row.update(out)
    row["wall_time"] = time.perf_counter() - t0
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row
