"""The Mars powered-descent problems (convex; solved by `guidance.convex.solve_lcvx`)."""

from __future__ import annotations

from crosscheck.catalogue import register
from ocp.seed.mars import mars_min_error, mars_min_fuel

__all__: list[str] = []


@register(
    "mars-min-fuel",
    summary="Mars pinpoint landing, minimum fuel by lossless convexification (P4)",
    kind="convex",
    source="Acikmese & Ploen 2007, JGCD 30(5); data as used in public re-implementations",
)
def _mars_min_fuel():
    return mars_min_fuel()


@register(
    "mars-min-error",
    summary="Mars landing, minimum landing error (P3) then minimum fuel (P4)",
    kind="convex",
    source="Blackmore, Acikmese & Scharf 2010, JGCD 33(4); data as used in public "
    "re-implementations",
)
def _mars_min_error():
    return mars_min_error()
