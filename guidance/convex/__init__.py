"""guidance.convex: lossless-convexification SOCPs for powered descent (CVXPY + Clarabel)."""

__all__: list[str] = []
