"""Comparing two solutions of one problem: cost, final time, switches, and trajectories.

Trajectories with different final times are compared on normalised time s = t / tf, on a
common uniform grid; errors are relative to the larger of the two signals' magnitudes per
component (so a state in metres and one in kilograms weigh alike).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from indirect import PMPSystem, evaluate_on_grid, pmp_system
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["Comparison", "compare_trajectories", "switching_times", "relative_gap"]


def relative_gap(a: float, b: float) -> float:
    """|a - b| / max(|a|, |b|, tiny)."""
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def switching_times(problem: OptimalControlProblem, traj: Trajectory, pmp: PMPSystem | None = None):
    """Zero crossings of each bang-bang channel's switching function S = dH/du along ``traj``.

    Returns ``{channel: [t_switch, ...]}`` (linear interpolation between the bracketing nodes);
    needs the trajectory's costate. Channels where H is quadratic in u have no switches, and
    singular channels (S identically zero along the arc, `PMPSystem.singular_channels`) are
    left out.
    """
    pmp = pmp or pmp_system(problem)
    channels = pmp.structure.affine_channels
    if not channels or traj.costate is None:
        return {}
    S = evaluate_on_grid(pmp.switching, traj.t, traj.x, traj.costate, problem.parameter_values)[0]
    singular = pmp.singular_channels(traj.t, traj.x, traj.costate, tol=1e-6)
    out = {}
    for k, ch in enumerate(channels):
        if ch in singular:  # S vanishes along the arc: its sign changes are round-off
            continue
        s = S[k]
        scale = np.max(np.abs(s))
        if scale == 0:
            out[ch] = []
            continue
        sign = np.sign(np.where(np.abs(s) < 1e-9 * scale, 0.0, s))
        nz = np.nonzero(sign)[0]
        ts = []
        for i, j in zip(nz[:-1], nz[1:]):
            if sign[i] == sign[j]:
                continue
            if j == i + 1:  # a crossing inside one interval: interpolate linearly
                ts.append(float(traj.t[i] - s[i] * (traj.t[j] - traj.t[i]) / (s[j] - s[i])))
            else:  # S vanished on nodes i+1 .. j-1: the switch is at their centre
                ts.append(float(0.5 * (traj.t[i + 1] + traj.t[j - 1])))
        out[ch] = ts
    return out


@dataclass(frozen=True)
class Comparison:
    """Differences between two solutions (b measured against a)."""

    cost_gap: float
    final_time_gap: float
    state_error: float
    control_error: float
    costate_error: float | None
    switches: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "cost_gap": self.cost_gap,
            "final_time_gap": self.final_time_gap,
            "state_error": self.state_error,
            "control_error": self.control_error,
            "costate_error": self.costate_error,
            "switches": self.switches,
        }


def _relative_error(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.maximum(np.max(np.abs(a), axis=1), np.max(np.abs(b), axis=1))
    scale = np.where(scale > 0, scale, 1.0)
    return float(np.max(np.abs(a - b) / scale[:, None]))


def compare_trajectories(
    problem: OptimalControlProblem,
    a: Trajectory,
    b: Trajectory,
    *,
    cost_a: float,
    cost_b: float,
    points: int = 201,
    exclude_switches: float = 0.02,
) -> Comparison:
    """Compare ``b`` against ``a`` on a common normalised grid.

    Near a switch of a bang-bang control the two controls legitimately differ over a mesh
    interval; points within ``exclude_switches`` (fraction of tf), or two mesh intervals, of a
    switch of ``a`` are left out of the control error.
    """
    s = np.linspace(0.0, 1.0, points)
    ta, tb = a.t[0] + s * (a.tf - a.t[0]), b.t[0] + s * (b.tf - b.t[0])
    xa, xb = a(ta), b(tb)
    ua, ub = a.control_at(ta), b.control_at(tb)
    pmp = pmp_system(problem)
    switches_a = switching_times(problem, a, pmp)
    switches_b = switching_times(problem, b, pmp)
    keep = np.ones(points, bool)
    window = max(exclude_switches * (a.tf - a.t[0]), 2 * np.diff(a.t).max(), 2 * np.diff(b.t).max())
    for ts in switches_a.values():
        for tsw in ts:
            keep &= np.abs(ta - tsw) > window
    costate_error = None
    if a.costate is not None and b.costate is not None:
        costate_error = _relative_error(a.costate_at(ta), b.costate_at(tb))
    return Comparison(
        cost_gap=relative_gap(cost_a, cost_b),
        final_time_gap=relative_gap(a.tf, b.tf),
        state_error=_relative_error(xa, xb),
        control_error=_relative_error(ua[:, keep], ub[:, keep]) if keep.any() else 0.0,
        costate_error=costate_error,
        switches={"a": switches_a, "b": switches_b},
    )
