"""Part IV: the nonlinear lander by collocation
============================================

Part IV: the nonlinear lander near hover solved by indirect collocation (solve_bvp).

The 14-state PMP boundary-value problem (states, costates; u* by pointwise minimisation of H)
is derived from the problem by CasADi AD and warm-started from the LQR solution of the
as-published hover plant, with costate p = 2 S x.

Run: python examples/06_nonlinear_hover_collocation.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from indirect import CollocationOptions, solve_collocation, solve_riccati  # noqa: E402
from ocp.seed import (  # noqa: E402
    NONLINEAR_HORIZON,
    NONLINEAR_X0,
    nonlinear_hover_problem,
    regulation_problem,
)

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="lander-ex06-"))
out.mkdir(parents=True, exist_ok=True)

# Warm start: LQR on the linear hover plant over the same 4 s, 201 nodes.
grid = np.linspace(0.0, NONLINEAR_HORIZON, 201)
lqr = solve_riccati(
    regulation_problem(initial_state=NONLINEAR_X0, tf=NONLINEAR_HORIZON), t_grid=grid
)

problem = nonlinear_hover_problem()
result = solve_collocation(problem, options=CollocationOptions(tol=1e-6), guess=lqr)
result.raise_if_failed()  # strict mode: a failed solve would come back as data otherwise
tr = result.trajectory
R = problem.quadratic_weights.R
effort = np.trapezoid(np.einsum("it,ij,jt->t", tr.u, R, tr.u), tr.t)
print(f"status: {result.message}")
print(f"mesh nodes {result.mesh_nodes}, max residual {result.max_residual:.2e}, "
      f"boundary residual {result.bc_residual:.1e}")  # fmt: skip
print(f"control effort {effort:.2f}, total cost {result.cost:.3f}")
print(f"H = {result.hamiltonian.mean():.4f} with drift {result.hamiltonian_drift:.1e}")
print(f"costate at t = 0 (p = dV/dx): {np.round(tr.costate[:, 0], 3)}")

fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
for i, name in enumerate(tr.state_names):
    axes[0].plot(tr.t, tr.x[i], label=name)
    axes[1].plot(tr.t, tr.costate[i], label=f"p_{name}")
axes[2].plot(tr.t, result.hamiltonian - result.hamiltonian[-1])
axes[0].set_title("states (PMP)")
axes[1].set_title("costates p = dV/dx")
axes[2].set_title("H(t) - H(tf)")
for ax in axes:
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
axes[0].legend(fontsize=7)
axes[1].legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "nonlinear_hover_collocation.png", dpi=100)
print(f"figure written to {out / 'nonlinear_hover_collocation.png'}")
