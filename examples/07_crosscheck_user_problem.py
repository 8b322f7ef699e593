"""Certify your own problem
========================

Certify your own problem: solve it directly, recover the costate from the NLP duals, start the
indirect solver from them, and let the PMP certificate judge both.

The problem is not the lander: a Van der Pol oscillator steered to rest at minimum effort,
with a bounded control (Bryson & Ho's classic test of indirect methods).

Run: python examples/07_crosscheck_user_problem.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

import casadi as ca
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from crosscheck import certify, recover_costate  # noqa: E402
from guidance.direct import HermiteSimpson, solve_direct  # noqa: E402
from indirect import solve_collocation  # noqa: E402
from ocp import FixedTime, OptimalControlProblem  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="lander-ex07-"))
out.mkdir(parents=True, exist_ok=True)

x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
problem = OptimalControlProblem(
    name="van-der-pol",
    state=x,
    control=u,
    dynamics=ca.vertcat(x[1], -x[0] + (1 - x[0] ** 2) * x[1] + u),
    running_cost=x[0] ** 2 + x[1] ** 2 + u**2,
    terminal_cost=10 * (x[0] ** 2 + x[1] ** 2),
    initial_state=[1.0, 0.0],
    final_time=FixedTime(5.0),
    control_lower=[-0.75],
    control_upper=[1.0],
    state_names=("x1", "x2"),
    control_names=("u",),
)

# 1. Directly: an NLP solved by IPOPT; the costate comes from its multipliers.
direct = solve_direct(problem, HermiteSimpson(intervals=100)).raise_if_failed()
recovered = recover_costate(problem, direct)  # p = dV/dx, H = L + p^T f (see its docstring)
# tolerances are measured: the certificate re-solves on half the intervals (cached build)
cert_direct = certify(problem, recovered)

# 2. Indirectly, started from the direct solution's costate: no hand-guessed costate.
indirect = solve_collocation(problem, guess=recovered.trajectory).raise_if_failed()
cert_indirect = certify(problem, indirect)  # solve_bvp's own residual sets its tolerances

gap = abs(direct.cost - indirect.cost) / abs(indirect.cost)
print(f"cost: direct {direct.cost:.8f}, indirect {indirect.cost:.8f}, relative gap {gap:.1e}")
for cert in (cert_direct, cert_indirect):
    verdict = cert.verdict.value
    worst = max(cert.checks, key=lambda c: c.value / c.tolerance)
    print(f"{cert.method:16s} certificate: {verdict}; tightest check {worst.name}: "
          f"{worst.value:.1e} vs {worst.tolerance:.1e}")  # fmt: skip
    print(f"  (tolerance from {worst.tolerance_source})")

fig, axes = plt.subplots(1, 3, figsize=(11, 3))
for label, tr, style in (("direct (duals)", recovered.trajectory, "--"),
                         ("indirect", indirect.trajectory, "-")):  # fmt: skip
    axes[0].plot(tr.t, tr.x[0], style, label=f"{label}: x1")
    axes[1].plot(tr.t, tr.u[0], style, label=label)
    axes[2].plot(tr.t, tr.costate[0], style, label=f"{label}: p1")
for ax, title in zip(axes, ("state", "control (box -0.75 .. 1)", "costate")):
    ax.set_title(title)
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "crosscheck.png", dpi=100)
print(f"figure written to {out / 'crosscheck.png'}")
