"""The library's named tolerances: one place for the thresholds that decide structure.

Each is a *relative* threshold with the reason for its size; the certificate's own tolerances
are not here (they are measured, `crosscheck.certificate`), only the decisions made before
anything is measured.

Singular channels. A control channel that enters H affinely is singular along an arc when
its switching function vanishes there, ``max |S_i| <= tol (1 + max |lam|)``
(`indirect.PMPSystem.singular_channels`). How small "vanishes" is depends on how the costate
was obtained:

``SINGULAR_EXACT`` (1e-8)
    The default: a costate integrated with the state to an integrator's tolerance.
``SINGULAR_SHOOTING`` (1e-7)
    The channels a converged shooting solve reports (`indirect.ShootingResult`): a decade
    above the default for the Newton residual the solve stops at.
``SINGULAR_DIRECT`` (1e-6)
    A costate recovered from an NLP's multipliers (the crosscheck's start of shooting, its
    switch detection): an interior-point solve stopped at IPOPT's tol has its multipliers only
    to about ``sqrt(tol)`` (the argument of `crosscheck.certificate`'s solver floor).

The values are the ones the library has always used at those places, gathered here; none was
tuned on a problem.
"""

from __future__ import annotations

__all__ = ["SINGULAR_DIRECT", "SINGULAR_EXACT", "SINGULAR_SHOOTING"]

SINGULAR_EXACT = 1e-8
SINGULAR_SHOOTING = 1e-7
SINGULAR_DIRECT = 1e-6
