"""Problem data and builders for the seed report's studies (pure data; no solvers)."""

from ocp.seed.lq import (
    COST_PRESETS,
    REGULATION_X0,
    SEED_HORIZON,
    SEED_POINTS,
    TRACKING_HOVER_ALTITUDE,
    TRACKING_X0,
    CostPreset,
    regulation_problem,
    seed_lander,
    seed_plant,
    tracking_problem,
)

__all__ = [
    "COST_PRESETS",
    "REGULATION_X0",
    "SEED_HORIZON",
    "SEED_POINTS",
    "TRACKING_HOVER_ALTITUDE",
    "TRACKING_X0",
    "CostPreset",
    "regulation_problem",
    "seed_lander",
    "seed_plant",
    "tracking_problem",
]
