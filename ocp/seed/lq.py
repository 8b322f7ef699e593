"""Problem data of the seed report's Parts I and II (linear-quadratic regulation and tracking).

Sources: the seed report (``docs/reference/seed-report.txt``), Sections IV-V, and the data it
leaves out, from ``docs/reference/seed-notes.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ocp.errors import ProblemDefinitionError
from ocp.linear import LinearPlant, lq_problem
from ocp.models.planar import SEED_GRAVITY, PlanarLander, PlanarLanderParameters
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = [
    "CostPreset",
    "COST_PRESETS",
    "SEED_HORIZON",
    "SEED_POINTS",
    "REGULATION_X0",
    "TRACKING_X0",
    "TRACKING_HOVER_ALTITUDE",
    "seed_lander",
    "seed_plant",
    "regulation_problem",
    "tracking_problem",
]

# Source: seed-notes.md, "Parts I and II": horizon 20 s sampled at 401 uniform points.
SEED_HORIZON = 20.0
SEED_POINTS = 401
# Source: seed-notes.md, "Parts I and II": the regulation initial deviation.
REGULATION_X0 = np.array([5.0, 8.0, 2.0, -1.5, 0.08, 0.0, 0.3])
# Source: seed report, Section V, "Scenario": x0_trk.
TRACKING_X0 = np.array([-12.0, 15.0, -4.0, 3.0, -0.25, 0.4, -0.8])
# Source: seed report, Section V: the tracking manoeuvre is flown about a hover point 12 m up.
TRACKING_HOVER_ALTITUDE = 12.0


@dataclass(frozen=True)
class CostPreset:
    """Diagonal weights of one Part I preset: Q, R, Qf (no 1/2 factors)."""

    name: str
    Q: tuple[float, ...]
    R: tuple[float, ...]
    Qf: tuple[float, ...]


# Source: seed report, Section IV, "Cost Tuning" table (scaled_id: Qf "same as Q").
_Q_BASE = (1, 1, 0.5, 0.5, 10, 5, 0.01)
_QF_BASE = (10, 10, 1, 1, 50, 20, 0.1)
_SCALED = (1e-2, 1e-2, 0.04, 0.04, 25, 4, 1)
COST_PRESETS: dict[str, CostPreset] = {
    p.name: p
    for p in (
        CostPreset("balanced", _Q_BASE, (0.1, 1), _QF_BASE),
        CostPreset("pos_heavy", (20, 20, 2, 2, 5, 2, 0.01), (0.1, 1), (50, 50, 5, 5, 20, 10, 0.1)),
        CostPreset(
            "att_heavy", (1, 1, 0.5, 0.5, 50, 25, 0.01), (0.1, 2), (10, 10, 1, 1, 100, 50, 0.1)
        ),
        CostPreset("cheap_th", _Q_BASE, (0.01, 1), _QF_BASE),
        CostPreset("exp_trq", _Q_BASE, (0.1, 10), _QF_BASE),
        CostPreset("scaled_id", _SCALED, (1, 1), _SCALED),
    )
}


def seed_lander() -> PlanarLander:
    """The planar lander with the gravity the report's tables were computed with (9.8)."""
    return PlanarLander(PlanarLanderParameters(gravity=SEED_GRAVITY))


def seed_plant(trim: str = "hover", linearization: str = "published") -> LinearPlant:
    """The linear plant of Part I.

    Parameters
    ----------
    trim : {"hover", "descent"}
        Hover LTI or descent LTV along m0 exp(-alpha g t).
    linearization : {"published", "derived"}
        The matrices as printed in the report, or derived from the EOM by AD (seed-notes.md:
        they differ in the sign of A[v_x, theta]; the derived hover plant also carries the
        hover-burn drift, which `lq_problem` keeps only when asked).
    """
    lander = seed_lander()
    table = {
        ("hover", "published"): lander.published_hover_plant,
        ("hover", "derived"): lander.hover_plant,
        ("descent", "published"): lander.published_descent_plant,
        ("descent", "derived"): lander.descent_plant,
    }
    if trim not in ("hover", "descent"):
        raise ProblemDefinitionError("trim", "'hover' or 'descent'", trim)
    if linearization not in ("published", "derived"):
        raise ProblemDefinitionError("linearization", "'published' or 'derived'", linearization)
    return table[trim, linearization]()


def regulation_problem(
    *,
    trim: str = "hover",
    preset: str = "balanced",
    linearization: str = "published",
    initial_state: ArrayLike = REGULATION_X0,
    tf: float = SEED_HORIZON,
    drift: bool = False,
) -> OptimalControlProblem:
    """Part I: fixed-time LQ regulation of the linearized lander to the trim.

    ``drift`` keeps the plant's affine term c(t) (the hover burn -alpha m0 g of the derived
    hover plant; zero for the printed matrices and for the descent trim).

    The control box is the actuator range in deviation form (dT in [-m0 g, 300 - m0 g],
    tau in [-30, 30]); the Riccati sweep ignores it and its forward simulation clips to it.
    """
    if preset not in COST_PRESETS:
        raise ProblemDefinitionError("preset", f"one of {', '.join(COST_PRESETS)}", preset)
    cp = COST_PRESETS[preset]
    lander = seed_lander()
    plant = seed_plant(trim, linearization)
    return lq_problem(
        plant,
        name=f"regulate-{trim}",
        Q=cp.Q,
        R=cp.R,
        Qf=cp.Qf,
        initial_state=initial_state,
        tf=tf,
        drift=drift,
        description=f"Part I LQ regulation about the {trim} trim ({plant.name}, preset {preset})",
        **lander.problem_fields(),
    )


def tracking_problem(
    reference: Trajectory,
    *,
    preset: str = "balanced",
    linearization: str = "published",
    initial_state: ArrayLike = TRACKING_X0,
    tf: float = SEED_HORIZON,
) -> OptimalControlProblem:
    """Part II: LQ tracking of ``reference`` on the hover plant, no terminal cost.

    ``J = integral (x - x_ref)^T Q (x - x_ref) + u^T R u dt`` with the preset's Q and R
    (seed report, Section V).
    """
    if not isinstance(reference, Trajectory):
        raise ProblemDefinitionError("reference", "a Trajectory", type(reference).__name__)
    cp = COST_PRESETS[preset]
    lander = seed_lander()
    plant = seed_plant("hover", linearization)
    if reference.n_x != plant.n_x:
        raise ProblemDefinitionError("reference.x", f"{plant.n_x} states", reference.n_x)
    return lq_problem(
        plant,
        name="track",
        Q=cp.Q,
        R=cp.R,
        Qf=None,
        reference=reference,
        initial_state=initial_state,
        tf=tf,
        description="Part II LQ tracking of the Part I optimal regulation trajectory",
        **lander.problem_fields(),
    )
