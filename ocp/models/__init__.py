"""Vehicle models written once in CasADi."""

from ocp.models.planar import IU, IX, SEED_GRAVITY, PlanarLander, PlanarLanderParameters

__all__ = ["IU", "IX", "SEED_GRAVITY", "PlanarLander", "PlanarLanderParameters"]
