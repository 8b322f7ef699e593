"""guidance.convex: lossless-convexification SOCPs for powered descent (CVXPY + Clarabel)."""

from guidance.convex.lcvx import (
    HOLDS,
    ClarabelOptions,
    ConvexLandingGuidance,
    LcvxResult,
    TfEvaluation,
    TfSearch,
    constraint_violation,
    solve_lcvx,
)
from guidance.convex.resimulate import Resimulation, resimulate

__all__ = [
    "HOLDS",
    "ClarabelOptions",
    "ConvexLandingGuidance",
    "LcvxResult",
    "Resimulation",
    "TfEvaluation",
    "TfSearch",
    "constraint_violation",
    "resimulate",
    "solve_lcvx",
]
