"""Convex powered-descent guidance (LCVX)
======================================

Convex powered-descent guidance on the A&P 2007 Mars example (lossless convexification).

Solves minimum-fuel P4 with a search over tf, checks that the relaxation is tight, re-simulates
the thrust command through the nonlinear dynamics, re-plans from a perturbed state with the
guidance object built once (DPP), and solves Blackmore's minimum-landing-error case for a target
out of reach. Figures go to the folder given as argv[1] (default: a new temporary folder).

    python examples/05_convex_landing.py [OUT_DIR]
"""

from __future__ import annotations

import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from guidance.convex import ConvexLandingGuidance, resimulate  # noqa: E402
from ocp.seed.mars import mars_min_error, mars_min_fuel  # noqa: E402


def main(out_dir: str | None = None) -> dict:
    out = Path(out_dir or tempfile.mkdtemp(prefix="lander-05-"))
    out.mkdir(parents=True, exist_ok=True)

    problem = mars_min_fuel(intervals=60)
    guidance = ConvexLandingGuidance(problem)  # built once: P4 and the elastic search SOCP
    res = guidance.solve()  # tf searched in the paper's bracket
    sim = resimulate(problem, res.trajectory)
    print(f"{problem.name}: {res.message}")
    print(
        f"  tf = {res.final_time:.3f} s ({res.tf_search.solves} SOCPs in the search), "
        f"fuel = {res.fuel:.3f} kg, lossless gap = {res.lossless_gap:.2e}, "
        f"re-simulation miss = {sim.position_miss:.3f} m"
    )

    # Re-plan from a perturbed state at the same tf: new Parameter values, no re-build.
    again = guidance.solve(
        res.final_time, initial_position=[1550.0, 50.0, 1950.0], initial_velocity=[-72, 3, 98]
    )
    print(f"  re-plan from a perturbed state: {again.status.name}, fuel = {again.fuel:.3f} kg")

    # A target out of reach: P3 finds the minimum landing error, P4 lands that far.
    far = replace(mars_min_error(intervals=40), initial_position=[1500.0, 0.0, 5000.0])
    far_res = ConvexLandingGuidance(far).solve()
    print(
        f"mars-min-error with r0 5 km downrange: {far_res.status.name}; minimum landing "
        f"error {far_res.p3.landing_error:.1f} m, P4 lands {far_res.landing_error:.1f} m away"
    )

    t, x, T = res.trajectory.t, res.trajectory.x, res.trajectory.u
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    horiz = np.linalg.norm(x[1:3], axis=0)
    axes[0].plot(horiz, x[0], ".-", label="planned")
    axes[0].plot(
        np.linalg.norm(sim.trajectory.x[1:3], axis=0),
        sim.trajectory.x[0],
        "--",
        label="re-simulated",
    )
    h = np.array([0, horiz.max()])
    axes[0].plot(h, h / np.tan(np.radians(problem.glide_slope_deg)), "r:", label="glide slope")
    axes[0].set(xlabel="horizontal distance [m]", ylabel="altitude [m]")
    axes[0].legend()
    axes[1].plot(t, np.linalg.norm(T, axis=0))
    for bound in (problem.vehicle.thrust_min, problem.vehicle.thrust_max):
        axes[1].axhline(bound, color="r", ls="--")
    axes[1].set(xlabel="t [s]", ylabel="||T|| [N]")
    axes[2].plot(t, x[6])
    axes[2].axhline(problem.vehicle.dry_mass, color="r", ls="--")
    axes[2].set(xlabel="t [s]", ylabel="mass [kg]")
    path = out / "05_convex_landing.png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    print(f"figure: {path}")
    return {"result": res, "resimulation": sim, "far": far_res, "figure": path}


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
