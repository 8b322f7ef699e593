"""The convergence figure of successive convexification (SCvx / PTR) for the report.

One row of three panels per call, each over the subproblems solved: the candidate's discrete
cost, its largest scaled constraint violation (dynamics defects, path, terminal; the iterate
is feasible below the solver's ``feasibility_tol``), and the trust radius (SCvx, inf-norm of
the scaled step) or the trust-region weight (PTR). Rejected SCvx steps are open markers.
"""

from __future__ import annotations

import numpy as np

from lander.plots import panel_grid, panel_title

__all__ = ["scp_convergence_figure"]

_PANELS = (
    ("cost", "cost J", False),
    ("defect", "max scaled violation", True),
    ("trust", "trust radius / weight", True),
)


def scp_convergence_figure(results: dict, title: str):
    """Cost, constraint violation and trust region per iteration of each SCP result.

    Parameters
    ----------
    results : dict of str -> guidance.convex.ScpResult
        Label -> result (converged or not: a failed solve's history is the interesting one).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = panel_grid(1, 3, panel=(2.9, 1.9), left=0.75)
    for label, res in results.items():
        it = res.history_array("iteration")
        accepted = np.array([h.accepted for h in res.history], dtype=bool)
        for ax, (field, _, logy) in zip(axes[0], _PANELS):
            y = res.history_array(field)
            if logy:  # a zero violation (an exactly feasible iterate) has no logarithm
                y = np.where(y > 0, y, np.nan)
            (line,) = ax.plot(it, y, "-", lw=1, label=f"{label} ({res.status.name})")
            ax.plot(it[accepted], y[accepted], "o", ms=3, color=line.get_color())
            ax.plot(it[~accepted], y[~accepted], "o", ms=4, mfc="none", color=line.get_color())
    for ax, (_, ylabel, logy) in zip(axes[0], _PANELS):
        if logy:
            ax.set_yscale("log")
        ax.set_xlabel("iteration")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
        panel_title(ax, ylabel, 8)
    axes[0, 0].legend(fontsize=6)
    fig.suptitle(title, fontsize=10)
    return fig
