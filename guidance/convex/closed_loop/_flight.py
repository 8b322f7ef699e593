"""The record of one closed-loop flight: truth samples and constraint violations."""

from __future__ import annotations

import numpy as np

from guidance.convex.closed_loop.plant import TruthPlant
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IX3, PointMassLander
from ocp.trajectory import Trajectory

__all__ = ["FlightLog", "violations"]


class FlightLog:
    """Truth samples (t, x, true thrust) along the flight."""

    def __init__(self, plant: TruthPlant, y0: np.ndarray) -> None:
        self.plant, self.y0 = plant, np.array(y0[:7])
        self.t: list[float] = []
        self.x: list[np.ndarray] = []
        self.u: list[np.ndarray] = []

    def add(self, t: float, y: np.ndarray, u: np.ndarray) -> None:
        thrust = self.plant.thrust(t, y, u)
        self.t.append(float(t))
        self.x.append(np.array(y[:7]))
        self.u.append(thrust)

    def trajectory(self) -> Trajectory:
        if len(self.t) < 2:  # aborted before the first step: the initial state, no thrust
            self.t, self.x, self.u = [0.0, 0.0], [self.y0, self.y0], [np.zeros(3)] * 2
        return Trajectory.labelled(
            PointMassLander,
            t=np.array(self.t),
            x=np.array(self.x).T,
            u=np.array(self.u).T,
            meta={"closed_loop": True},
        )


def violations(pr: PoweredDescentProblem, traj: Trajectory) -> dict[str, float]:
    """Relative violations along the truth trajectory (see `ClosedLoopResult.violations`);
    the thrust lower bound over the samples where the engine is on."""
    veh = pr.vehicle
    r, m, T = traj.x[0:3], traj.x[IX3.m], traj.u
    tn = np.linalg.norm(T, axis=0)
    dist = max(float(np.linalg.norm(pr.initial_position - pr.target)), 1.0)
    # The engine off (the fall after the guidance, the descent's coast) is not a throttle
    # below rho1: the lower bound is judged where the engine burns.
    on = tn[tn > 0.0]
    low = float(np.max(veh.thrust_min - on)) if on.size else 0.0
    out = {
        "thrust_min": max(0.0, low) / veh.thrust_max,
        "thrust_max": max(0.0, float(np.max(tn - veh.thrust_max))) / veh.thrust_max,
        "dry_mass": max(0.0, veh.dry_mass - float(np.min(m))) / veh.wet_mass,
    }
    if pr.glide_slope_deg is not None:
        cot = 1.0 / np.tan(np.deg2rad(pr.glide_slope_deg))
        rel = r - pr.target[:, None]
        g = cot * np.linalg.norm(rel[1:3], axis=0) - rel[0]
        out["glide_slope"] = max(0.0, float(np.max(g))) / dist
    return out
