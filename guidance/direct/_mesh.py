"""Normalized meshes with a node at each breakpoint (`mesh_nodes`), shared by every method."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ocp.errors import ProblemDefinitionError

__all__ = ["mesh_nodes"]


def _check_int(name: str, value, lo: int, hi: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ProblemDefinitionError(name, "an integer", value)
    if value < lo or (hi is not None and value > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ProblemDefinitionError(name, f"an integer {rng}", value)
    return int(value)


def mesh_nodes(
    intervals: int, breakpoints: ArrayLike = (), density: Sequence[float] = ()
) -> np.ndarray:
    """Normalized mesh nodes (N + 1,) with a node at every breakpoint, uniform in between.

    Parameters
    ----------
    intervals : int
        N, the number of intervals.
    breakpoints : sequence of float, shape (K,)
        Normalized times in (0, 1), strictly increasing, that must be nodes.
    density : sequence of float, shape (K + 1,), optional
        Relative node density of each piece ``[s_j, s_{j+1}]`` (default: equal).

    Returns
    -------
    numpy.ndarray, shape (N + 1,)
        The nodes. The N intervals are shared among the K + 1 pieces in proportion to
        ``length x density`` (largest remainder, at least one each), so with equal densities
        the steps of neighbouring pieces differ by no more than rounding. No breakpoints:
        ``linspace(0, 1, N + 1)``.

    Raises
    ------
    ProblemDefinitionError
        Breakpoints not strictly increasing inside (0, 1), more pieces than intervals, or
        densities not K + 1 positive numbers.
    """
    bp = np.asarray(breakpoints, dtype=float).ravel()
    if bp.size == 0 and len(density) in (0, 1):
        if len(density) and not (np.isfinite(density[0]) and density[0] > 0):
            raise ProblemDefinitionError("density", "1 positive weight (one piece)", density)
        return np.linspace(0.0, 1.0, intervals + 1)
    edges = np.concatenate([[0.0], bp, [1.0]])
    if not (np.all(np.isfinite(bp)) and np.all(np.diff(edges) > 0)):
        raise ProblemDefinitionError(
            "breakpoints", "strictly increasing normalized times in (0, 1)", tuple(bp)
        )
    if bp.size + 1 > intervals:
        raise ProblemDefinitionError(
            "breakpoints", f"at most intervals - 1 = {intervals - 1} breakpoints", bp.size
        )
    w = np.ones(bp.size + 1) if len(density) == 0 else np.asarray(density, dtype=float)
    if w.shape != (bp.size + 1,) or not np.all(np.isfinite(w) & (w > 0)):
        raise ProblemDefinitionError(
            "density", f"{bp.size + 1} positive weights (one per piece)", tuple(np.ravel(w))
        )
    share = np.diff(edges) * w / np.dot(np.diff(edges), w) * intervals
    n = np.maximum(1, np.floor(share).astype(int))
    while n.sum() < intervals:  # largest remainder first
        n[np.argmax(share - n)] += 1
    while n.sum() > intervals:  # pieces forced up to one interval push the others down
        k = np.argmax(np.where(n > 1, n - share, -np.inf))
        n[k] -= 1
    pieces = [np.linspace(a, b, m + 1)[:-1] for a, b, m in zip(edges[:-1], edges[1:], n)]
    return np.concatenate([*pieces, [1.0]])
