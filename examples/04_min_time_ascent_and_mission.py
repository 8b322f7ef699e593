"""Minimum-time ascent and the mission by shooting
===============================================

Minimum-time ascent and the ascent -> landing mission by indirect shooting (seed Part III).

Run: ``python examples/04_min_time_ascent_and_mission.py [OUTPUT_DIR]`` (figures go to a
temporary folder when no folder is given). Headless-safe.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from indirect import PhaseSetup, PMPSystem, ShootingOptions, solve_mission, solve_shooting  # noqa: E402
from ocp.models.planar import IU, IX  # noqa: E402
from ocp.seed import ascent_problem, mission_problem  # noqa: E402


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    # Phase A: bang-bang thrust found from 12 seeded starts with a smoothing homotopy; the
    # torque is singular in vertical ascent and held at 0.
    options = ShootingOptions(homotopy=(0.01,), stall_iterations=10, integrator="cvodes")
    ascent = PhaseSetup(options=options, starts=12, seed=0, singular_controls={int(IU.tau): 0.0})
    prob = ascent_problem(0.0)
    res = solve_shooting(prob, options=options, starts=12, seed=0, singular_controls={1: 0.0})
    print(f"ascent: {res.message}; t1 = {res.final_time:.4f} s, switches {res.switch_times}")
    print(
        f"  starts converged {res.starts_converged}/{res.starts_tried}, "
        f"singular channels {res.singular_channels}"
    )
    tr = res.trajectory
    H = PMPSystem(prob, singular_controls={1: 0.0}).hamiltonian_along(tr.t, tr.x, tr.costate, tr.u)
    print(f"  max |H| along the arc = {np.max(np.abs(H)):.2e}")

    # The mission: the same ascent, then a free-time landing on flat ground (manifold M1).
    mission = solve_mission(mission_problem("flat"), phases=[ascent, PhaseSetup(starts=8)])
    print(f"mission: {mission.message}; mission time {mission.final_time:.4f} s")
    mt = mission.trajectory
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].plot(mt.t, mt.x[IX.pz])
    axes[0].set_xlabel("t [s]")
    axes[0].set_ylabel("p_z [m]")
    axes[1].plot(mt.t, mt.u[IU.dT])
    axes[1].axvline(mission.phase_start_times[1], color="k", ls=":")
    axes[1].set_xlabel("t [s] (dotted: handoff)")
    axes[1].set_ylabel("dT [N]")
    fig.savefig(out / "mission_flat.png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    print(f"figure written to {out / 'mission_flat.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="lander-")))
