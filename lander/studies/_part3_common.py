"""What Part III's study (`lander.studies.part3`) and its figures
(`lander.studies._part3_figures`) share: the seed report's mission numbers, the ascent's
singular torque and the Hamiltonian along a solution."""

from __future__ import annotations

import numpy as np

from indirect.pmp import PMPSystem
from ocp.models.planar import IU

# Source: seed report, Section VI, "Manifold Comparison" table and "Terminal sensitivity".
REPORT_MISSION = {
    "flat": {"mission_time": 8.097, "control_energy": 215.7, "touchdown": (0.0, 0.0)},
    "platform": {"mission_time": 7.315, "control_energy": 526.2, "touchdown": (0.0, 5.0)},
}
REPORT_SENSITIVITY = {"flat": 51.0, "platform": 1.9e3}
# The torque is singular in vertical ascent (S_tau = lam_omega / I = 0): held at 0 as in the
# report ("tau* = 0 throughout"); the solver then reports it among singular_channels.
ASCENT_SINGULAR = {int(IU.tau): 0.0}


def _hamiltonian(problem, result, singular=None) -> np.ndarray:
    pmp = PMPSystem(problem, singular_controls=singular)
    tr = result.trajectory
    return pmp.hamiltonian_along(tr.t, tr.x, tr.costate, tr.u)
