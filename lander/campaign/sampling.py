"""Seeded, reproducible sampling plans and their map to dispersions.

A plan is an (n, d) matrix of points in the unit cube: Monte Carlo (numpy's PCG64 from the seed),
scrambled Sobol or Latin hypercube (`scipy.stats.qmc`, seeded). Column j is mapped through the
inverse CDF of dimension j's distribution (normal: ``sigma * Phi^-1(p)``; uniform: ``lo +
(hi - lo) p``), so the same plan drives every distribution. Monte Carlo and Sobol plans are
prefix-stable (sample i does not depend on n), which is what lets a resumed campaign grow.
The navigation-noise seed of sample i is ``SeedSequence([seed, i])``'s first word.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.special import ndtri
from scipy.stats import qmc

from guidance.convex.closed_loop.plant import Dispersion
from lander.campaign.config import CampaignConfig, DispersionSpec
from ocp.errors import ProblemDefinitionError

__all__ = ["DIMENSIONS", "dispersion", "sample_plan", "sample_values"]

#: (name, distribution, axis) of every plan column of a closed-loop campaign.
DIMENSIONS = (
    *((f"position_offset_{i + 1}", "normal", i) for i in range(3)),
    *((f"velocity_offset_{i + 1}", "normal", i) for i in range(3)),
    ("mass_offset", "normal", None),
    ("thrust_scale", "normal", None),
    *((f"pointing_error_{i + 1}", "normal", i) for i in range(3)),
    ("isp_scale", "normal", None),
    *((f"disturbance_bias_{i + 1}", "uniform", i) for i in range(3)),
    *((f"gust_amplitude_{i + 1}", "uniform", i) for i in range(3)),
    *((f"gust_frequency_{i + 1}", "uniform", i) for i in range(3)),
    *((f"gust_phase_{i + 1}", "uniform", i) for i in range(3)),
)


def sample_plan(sampling: str, n: int, d: int, seed: int) -> np.ndarray:
    """Points of the unit cube, shape (n, d), reproducible from ``seed``."""
    if sampling == "monte-carlo":
        return np.random.default_rng(seed).random((n, d))
    if sampling == "sobol":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # n not a power of 2: still valid
            return qmc.Sobol(d, scramble=True, seed=seed).random(n)
    if sampling == "latin-hypercube":
        return qmc.LatinHypercube(d, seed=seed).random(n)
    raise ProblemDefinitionError("sampling", "monte-carlo, sobol or latin-hypercube", sampling)


def _spread(spec: DispersionSpec, name: str, axis):
    """(kind, a, b) of one dimension: normal sigma = a, or uniform on [a, b]."""
    base = name.rsplit("_", 1)[0] if axis is not None else name
    if base == "position_offset":
        return spec.position_sigma[axis], None
    if base == "velocity_offset":
        return spec.velocity_sigma[axis], None
    if base == "pointing_error":
        return spec.pointing_sigma[axis], None
    if name in ("mass_offset", "thrust_scale", "isp_scale"):
        key = {"mass_offset": "mass_sigma"}.get(name, f"{name}_sigma")
        return getattr(spec, key), None
    if base == "disturbance_bias":
        return -spec.disturbance_bias_max, spec.disturbance_bias_max
    if base == "gust_amplitude":
        return 0.0, spec.gust_amplitude_max
    if base == "gust_frequency":
        return spec.gust_frequency
    return 0.0, 2 * np.pi  # gust_phase


def sample_values(config: CampaignConfig, n: int | None = None) -> list[dict]:
    """The inputs of samples 0..n-1: ``{"sample": i, <dimension>: value, "nav_seed": int}``."""
    n = config.samples if n is None else n
    U = sample_plan(config.sampling, n, len(DIMENSIONS), config.seed)
    # Keep p away from 0 and 1: Phi^-1 is infinite there (a Sobol point can be exactly 0).
    U = np.clip(U, 1e-12, 1 - 1e-12)
    spec = config.dispersions
    cols = {}
    for j, (name, dist, axis) in enumerate(DIMENSIONS):
        a, b = _spread(spec, name, axis)
        cols[name] = a * ndtri(U[:, j]) if dist == "normal" else a + (b - a) * U[:, j]
    rows = []
    for i in range(n):
        row = {"sample": i, **{k: float(v[i]) for k, v in cols.items()}}
        row["nav_seed"] = int(np.random.SeedSequence([config.seed, i]).generate_state(1)[0])
        rows.append(row)
    return rows


def dispersion(values: dict, spec: DispersionSpec) -> Dispersion:
    """The `Dispersion` of one sample's values (`sample_values`)."""

    def vec(base):
        return [values[f"{base}_{i + 1}"] for i in range(3)]

    return Dispersion(
        position_offset=vec("position_offset"),
        velocity_offset=vec("velocity_offset"),
        mass_offset=values["mass_offset"],
        thrust_scale=values["thrust_scale"],
        pointing_error=vec("pointing_error"),
        isp_scale=values["isp_scale"],
        disturbance_bias=vec("disturbance_bias"),
        gust_amplitude=vec("gust_amplitude"),
        gust_frequency=vec("gust_frequency"),
        gust_phase=vec("gust_phase"),
        nav_position_sigma=spec.nav_position_sigma,
        nav_velocity_sigma=spec.nav_velocity_sigma,
        nav_seed=int(values["nav_seed"]),
    )
