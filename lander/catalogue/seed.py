"""Catalogue entries for the seed report's problems (Parts I-IV)."""

from __future__ import annotations

from indirect.riccati import solve_riccati
from lander.catalogue import register
from ocp import seed

_SOURCE = "seed report (docs/reference/seed-report.txt) with docs/reference/seed-notes.md"


@register(
    "regulate-hover",
    summary="Part I: LQ regulation on the hover LTI plant (as published), 20 s",
    kind="lq",
    source=_SOURCE,
)
def _regulate_hover():
    return seed.regulation_problem(trim="hover")


@register(
    "regulate-descent",
    summary="Part I: LQ regulation on the descent LTV plant m0 exp(-alpha g t), 20 s",
    kind="lq",
    source=_SOURCE,
)
def _regulate_descent():
    return seed.regulation_problem(trim="descent")


@register(
    "track",
    summary="Part II: LQ tracking of the Part I optimal trajectory from a displaced start",
    kind="lq",
    source=_SOURCE,
)
def _track():
    reference = solve_riccati(seed.regulation_problem(trim="hover")).trajectory
    return seed.tracking_problem(reference)


@register(
    "ascent",
    summary="Part III-A: minimum-time ascent to 8 m (bang-bang thrust, singular torque)",
    kind="bang-bang",
    source=_SOURCE,
)
def _ascent():
    return seed.ascent_problem(0.0)


@register(
    "mission-flat",
    summary="Part III: ascent, then free-time landing on flat ground (manifold M1)",
    kind="mission",
    source=_SOURCE,
)
def _mission_flat():
    return seed.mission_problem("flat")


@register(
    "mission-platform",
    summary="Part III: ascent, then free-time landing on a 5 m circular platform (M2)",
    kind="mission",
    source=_SOURCE,
)
def _mission_platform():
    return seed.mission_problem("platform")


@register(
    "nonlinear-hover",
    summary="Part IV: quadratic regulation of the full nonlinear lander near hover, 4 s",
    kind="nonlinear",
    source=_SOURCE,
)
def _nonlinear_hover():
    return seed.nonlinear_hover_problem()
