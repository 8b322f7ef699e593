"""The two Mars powered-descent data sets (pure data; no solvers).

References
----------
B. Acikmese, S. R. Ploen, J. Guid. Control Dyn. 30(5), 2007, Section V (minimum fuel, P4).
L. Blackmore, B. Acikmese, D. P. Scharf, J. Guid. Control Dyn. 33(4), 2010 (minimum landing
error, P3 then P4). Data as used in public re-implementations
(``docs/reference/convex-landing-data.md``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import PointMassParameters

__all__ = ["AP2007_VEHICLE", "BLACKMORE2010_VEHICLE", "mars_min_fuel", "mars_min_error"]

# Source: convex-landing-data.md, A&P 2007 table (the class defaults are this vehicle).
AP2007_VEHICLE = PointMassParameters()

# Source: convex-landing-data.md, Blackmore et al. 2010: same gravity and masses;
# alpha = 4.53e-4 s/m, rho1 = 4972 N, rho2 = 13260 N.
BLACKMORE2010_VEHICLE = replace(
    AP2007_VEHICLE, alpha=4.53e-4, thrust_min=4972.0, thrust_max=13260.0
)


def mars_min_fuel(intervals: int = 50) -> PoweredDescentProblem:
    """A&P 2007's Mars example: minimum fuel from r0 = [1500, 0, 2000] m, v0 = [-75, 0, 100] m/s
    to the origin, glide slope 86 deg from vertical, tf searched in the paper's bracket."""
    return PoweredDescentProblem(
        name="mars-min-fuel",
        vehicle=AP2007_VEHICLE,
        initial_position=np.array([1500.0, 0.0, 2000.0]),
        initial_velocity=np.array([-75.0, 0.0, 100.0]),
        glide_slope_deg=86.0,
        intervals=intervals,
        objective="min-fuel",
        description="Acikmese & Ploen 2007 Mars landing, minimum fuel (P4)",
    )


def mars_min_error(intervals: int = 50) -> PoweredDescentProblem:
    """Blackmore et al. 2010's Mars case: r0 = [1500, 500, 2000] m, v0 = [-75, 0, 100] m/s;
    minimum landing error (P3) then minimum fuel within that error (P4)."""
    return PoweredDescentProblem(
        name="mars-min-error",
        vehicle=BLACKMORE2010_VEHICLE,
        initial_position=np.array([1500.0, 500.0, 2000.0]),
        initial_velocity=np.array([-75.0, 0.0, 100.0]),
        glide_slope_deg=86.0,
        intervals=intervals,
        objective="min-error",
        description="Blackmore, Acikmese & Scharf 2010 Mars landing, min landing error (P3, P4)",
    )
