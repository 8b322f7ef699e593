"""indirect: Pontryagin methods with every condition derived from the problem by CasADi AD.

Riccati sweeps (finite-horizon LQR, tracking with feedforward), controllability tools, the PMP
system (Hamiltonian, adjoint, minimising control, transversality), shooting and collocation.
Costate convention everywhere: minimisation, H = L + p^T f, p(t) = dV/dx (LQR: p = 2 S x).
"""

from indirect.pmp import ControlStructure, PMPSystem, evaluate_on_grid
from indirect.shooting import (
    MissionResult,
    MultipleShooting,
    ShootingOptions,
    ShootingResult,
    SingleShooting,
    StartReport,
    solve_mission,
    solve_shooting,
)

__all__ = [
    "ControlStructure",
    "PMPSystem",
    "evaluate_on_grid",
    "MissionResult",
    "MultipleShooting",
    "ShootingOptions",
    "ShootingResult",
    "SingleShooting",
    "StartReport",
    "solve_mission",
    "solve_shooting",
]
