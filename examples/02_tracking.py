"""Part II: LQ-optimal tracking
============================

Part II: LQ-optimal tracking of the Part I trajectory (feedback + feedforward).

Run: python examples/02_tracking.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from indirect import solve_riccati  # noqa: E402
from ocp.seed import regulation_problem, tracking_problem  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="lander-ex02-"))
out.mkdir(parents=True, exist_ok=True)

reference = solve_riccati(regulation_problem()).trajectory
problem = tracking_problem(reference)  # any Trajectory can be the reference
result = solve_riccati(problem).raise_if_failed()
sweep, tr = result.sweep, result.trajectory

feedback = np.array([-sweep.gain(t) @ x for t, x in zip(tr.t, tr.x.T)]).T
feedforward = np.array([sweep.feedforward(t) for t in tr.t]).T
print(f"tracking cost: value function {result.predicted_cost:.1f}, simulated {result.cost:.1f}")
print(f"control energy {result.control_energy:.1f}; ||e(tf)|| = "
      f"{np.linalg.norm(tr.x[:, -1] - reference.x[:, -1]):.3f}")  # fmt: skip
print(f"costate at t = 0 (p = 2 (S x + v)): {np.round(tr.costate[:, 0], 3)}")

fig, ax = plt.subplots(figsize=(6, 3.2))
ax.plot(tr.t, feedback[0], label="dT feedback")
ax.plot(tr.t, feedforward[0], label="dT feedforward")
ax.set_xlabel("t [s]")
ax.set_ylabel("dT [N]")
ax.legend()
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(out / "tracking.png", dpi=100)
print(f"figure written to {out / 'tracking.png'}")
