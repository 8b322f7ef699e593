"""Part I: LQ regulation and controllability
=========================================

Part I: LQ regulation of the planar lander about hover and descent, and controllability.

Run: python examples/01_regulation_controllability.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from indirect import controllability, reachability_gramian, solve_riccati  # noqa: E402
from ocp.seed import regulation_problem, seed_plant  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="lander-ex01-"))
out.mkdir(parents=True, exist_ok=True)

# 1. Controllability of the frozen plants (the report's table, with g = 9.8).
for trim, t in (("hover", 0.0), ("descent", 15.0)):
    A, B, _ = seed_plant(trim, "published").at(t)
    rep = controllability(A, B)
    print(
        f"{trim:8s} t = {t:4.1f} s: rank {rep.rank}/7, sigma = {np.round(rep.singular_values, 4)}"
    )

# 2. The Gramian says how expensive that authority is over a horizon.
W = reachability_gramian(seed_plant("hover", "derived"), 0.0, 5.0)
print(f"hover Gramian over 5 s: condition number {np.linalg.cond(W):.3g}")

# 3. A Riccati sweep on each trim, flown with fixed-step RK4 and clipped controls.
fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
for trim in ("hover", "descent"):
    res = solve_riccati(regulation_problem(trim=trim))
    print(
        f"{trim:8s} LQR: status {res.status.name}, J = {res.cost:.2f} "
        f"(value function {res.predicted_cost:.2f}), energy {res.control_energy:.2f}"
    )
    tr = res.trajectory
    axes[0].plot(tr.t, tr.x[0], label=f"{trim}: p_x")
    axes[1].plot(tr.t, tr.u[0], label=f"{trim}: dT")
for ax in axes:
    ax.set_xlabel("t [s]")
    ax.legend()
    ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(out / "regulation.png", dpi=100)
print(f"figure written to {out / 'regulation.png'}")
