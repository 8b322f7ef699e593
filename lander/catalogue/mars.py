"""The Mars powered-descent problems (convex; solved by `guidance.convex.solve_lcvx`)."""

from __future__ import annotations

from lander.catalogue import register
from ocp.seed.mars import mars_min_error, mars_min_fuel

__all__: list[str] = []

# The NLPs of a convex landing are first order (the bang-bang thrust switches inside an
# interval), and at 100 intervals their N/2 = 50 measurement is pre-asymptotic: Hermite-Simpson's
# costate on mars-min-error is 2.3e-2 from LCVX's while its Richardson estimate says 1.0e-2. At
# 200 intervals the same comparison is 1.0e-4 and the estimate errs on the safe side.
CONVEX_NLP_INTERVALS = 200


@register(
    "mars-min-fuel",
    summary="Mars pinpoint landing, minimum fuel by lossless convexification (P4)",
    kind="convex",
    source="Acikmese & Ploen 2007, JGCD 30(5); data as used in public re-implementations",
    intervals=CONVEX_NLP_INTERVALS,
)
def _mars_min_fuel():
    return mars_min_fuel()


@register(
    "mars-min-error",
    summary="Mars landing, minimum landing error (P3) then minimum fuel (P4)",
    kind="convex",
    source="Blackmore, Acikmese & Scharf 2010, JGCD 33(4); data as used in public "
    "re-implementations",
    intervals=CONVEX_NLP_INTERVALS,
)
def _mars_min_error():
    return mars_min_error()
