"""Vehicle models written once in CasADi."""

from ocp.models.planar import IU, IX, SEED_GRAVITY, PlanarLander, PlanarLanderParameters

__all__ = ["IU", "IX", "SEED_GRAVITY", "PlanarLander", "PlanarLanderParameters"]
from ocp.models.point_mass import (  # noqa: E402
    IU3,
    IW3,
    IX3,
    IZ3,
    MARS_GRAVITY,
    PointMassLander,
    PointMassParameters,
)

__all__ += ["IU3", "IW3", "IX3", "IZ3", "MARS_GRAVITY", "PointMassLander", "PointMassParameters"]
