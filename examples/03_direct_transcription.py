"""Direct transcription with IPOPT
===============================

Direct transcription: the seed problems as NLPs solved by IPOPT through CasADi.

Run: ``python examples/03_direct_transcription.py [OUTPUT_DIR]`` (figures go to OUTPUT_DIR, or a
temporary folder). Headless-safe (matplotlib's Agg backend).

1. Part IV nonlinear hover with the four transcriptions (cost, iterations, times).
2. Build once, re-solve many: the same transcription re-solved from several initial states,
   warm-started from the previous solution.
3. The minimum-time ascent (bang-bang thrust) and the two-phase mission (ascent, then landing).
4. Costates from the NLP multipliers (p = dV/dx), plotted beside the states.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from guidance.direct import (  # noqa: E402
    DirectMultipleShooting,
    DirectTranscription,
    HermiteSimpson,
    Radau,
    Trapezoidal,
    solve_direct,
)
from lander import catalogue  # noqa: E402


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    print("1. nonlinear-hover with every transcription")
    problem = catalogue.get("nonlinear-hover")
    for method in (Trapezoidal(100), HermiteSimpson(100), Radau(100), DirectMultipleShooting(100)):
        r = solve_direct(problem, method)
        print(
            f"  {method.name:18s} order {method.order}  J = {r.cost:.8f}  "
            f"{r.stats.iterations:3d} it  build {r.stats.build_time:.3f} s  "
            f"solve {r.stats.wall_time:.3f} s  {r.status.name}"
        )

    print("2. build once, re-solve from new initial states (warm starts)")
    tr = DirectTranscription(problem, HermiteSimpson(100))
    previous = tr.solve()
    for scale in (0.5, 1.0, 1.5):
        r = tr.solve(initial_state=scale * problem.initial_state, guess=previous)
        print(f"  x0 x {scale:3.1f}: J = {r.cost:9.4f}  {r.stats.iterations} it  {r.status.name}")
        previous = r

    print("3. minimum-time ascent and the flat-ground mission")
    ascent = solve_direct(catalogue.get("ascent"), Radau(100))
    print(f"  ascent: t1 = {ascent.final_time:.4f} s (report: 2.16 s)")
    mission = solve_direct(catalogue.get("mission-flat"), Radau(100))
    print(
        f"  mission-flat: t1 = {mission.phase_start_times[1]:.4f} s, "
        f"t_f = {mission.final_time:.4f} s (report: 8.097 s), J = {mission.cost:.3f}"
    )

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    tr_m = mission.trajectory
    axes[0].plot(tr_m.t, tr_m.x[1], label="p_z [m]")
    axes[0].plot(tr_m.t, tr_m.x[0], label="p_x [m]")
    axes[1].plot(tr_m.t, tr_m.x[3], label="v_z [m/s]")
    axes[2].plot(tr_m.t, tr_m.u[0], label="dT [N]")
    for ax in axes:
        ax.axvline(mission.phase_start_times[1], color="k", ls=":")
        ax.legend()
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("mission-flat by Radau collocation: ascent, then landing")
    fig.savefig(out / "mission_flat.png", dpi=100, bbox_inches="tight")
    plt.close(fig)

    print("4. costates from the NLP multipliers")
    r = solve_direct(problem, Radau(100))
    ctr = r.costate_trajectory()  # the method's own dual-to-costate map, on its grid
    t, p = ctr.t, ctr.costate
    fig, ax = plt.subplots(figsize=(8, 4))
    for i, name in enumerate(problem.state_names):
        ax.plot(t, p[i], label=f"p_{name}")
    ax.set_xlabel("t [s]")
    ax.set_title("nonlinear-hover: costate p = dV/dx from the Radau defect multipliers")
    ax.legend(ncol=4, fontsize="small")
    fig.savefig(out / "nonlinear_hover_costate.png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    print(f"  |p(0)| = {np.linalg.norm(p[:, 0]):.4f}; figures in {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="lander-03-")))
