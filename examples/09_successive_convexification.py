"""Successive convexification (SCvx and PTR)
=========================================

Successive convexification (SCvx and PTR) of the seed's nonlinear hover, from a straight line.

The nonconvex problem (nonlinear EOM of the planar lander, quadratic cost, control box) goes
through `guidance.convex.solve_scvx` as it is stated: FOH control, RK4 discrete map with AD
sensitivities, one DPP subproblem re-solved by Clarabel, virtual control and trust region.
The cost is compared with the Hermite-Simpson and Radau transcriptions on the same 40
intervals, and the convergence history (cost, defect, trust radius) is plotted.

Run: python examples/09_successive_convexification.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from guidance.convex import PTROptions, SCvxOptions, solve_ptr, solve_scvx  # noqa: E402
from guidance.direct import HermiteSimpson, Radau, solve_direct  # noqa: E402
from ocp.seed import nonlinear_hover_problem  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="lander-ex08-"))
out.mkdir(parents=True, exist_ok=True)

N = 40
problem = nonlinear_hover_problem()
scvx = solve_scvx(problem, options=SCvxOptions(intervals=N)).raise_if_failed()
ptr = solve_ptr(problem, options=PTROptions(intervals=N)).raise_if_failed()
hs = solve_direct(problem, HermiteSimpson(N), guess=scvx.trajectory)
radau = solve_direct(problem, Radau(N), guess=scvx.trajectory)

print(f"SCvx: {scvx.message}; cost {scvx.cost:.8f}")
print(f"PTR:  {ptr.message}; cost {ptr.cost:.8f}")
for name, res in (("hermite-simpson", hs), ("radau", radau)):
    print(f"{name:16s} cost {res.cost:.8f}  |SCvx - {name}| / cost = "
          f"{abs(scvx.cost - res.cost) / abs(res.cost):.1e}")  # fmt: skip
print("iter      cost          defect    trust   ratio")
for it in scvx.history:
    print(f"{it.iteration:4d}  {it.cost:12.6f}  {it.defect:9.2e}  {it.trust:6.3g}  {it.ratio:6.3f}")

fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
for res, label in ((scvx, "SCvx"), (ptr, "PTR")):
    k = res.history_array("iteration")
    axes[0].plot(k, res.history_array("cost"), "o-", label=label)
    axes[1].semilogy(k, res.history_array("defect") + 1e-16, "o-", label=label)
axes[2].semilogy(scvx.history_array("iteration"), scvx.history_array("trust"), "o-")
axes[0].set_title("discrete cost of the candidate")
axes[1].set_title("largest scaled defect")
axes[2].set_title("SCvx trust radius (scaled)")
for ax in axes:
    ax.set_xlabel("iteration")
    ax.grid(alpha=0.3)
axes[0].legend()
fig.tight_layout()
fig.savefig(out / "scvx_convergence.png", dpi=110)
print(f"figure: {out / 'scvx_convergence.png'}")
