"""indirect: Pontryagin methods with every condition derived from the problem by CasADi AD.

Riccati sweeps (finite-horizon LQR, tracking with feedforward), controllability tools, the PMP
system (Hamiltonian, adjoint, minimising control, transversality), shooting and collocation.
Costate convention everywhere: minimisation, H = L + p^T f, p(t) = dV/dx (LQR: p = 2 S x).
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "Collocation": "indirect.collocation_options",
    "CollocationOptions": "indirect.collocation_options",
    "status_from_bvp": "indirect.collocation_options",
    "CollocationResult": "indirect.collocation",
    "CollocationSolver": "indirect.collocation",
    "ContinuationStep": "indirect.collocation",
    "solve_collocation": "indirect.collocation",
    "ControllabilityReport": "indirect.reachability",
    "controllability": "indirect.reachability",
    "controllability_matrix": "indirect.reachability",
    "minimum_energy": "indirect.reachability",
    "reachability_gramian": "indirect.reachability",
    "MissionResult": "indirect.mission",
    "PhaseSetup": "indirect.mission",
    "solve_mission": "indirect.mission",
    "ControlStructure": "indirect.pmp",
    "PMPSystem": "indirect.pmp",
    "pmp_system": "indirect.pmp",
    "SwitchedMinimiser": "indirect.minimiser",
    "powered_descent_minimiser": "indirect.landing",
    "powered_descent_switching": "indirect.landing",
    "LQData": "indirect.riccati",
    "RiccatiResult": "indirect.riccati",
    "RiccatiSweep": "indirect.riccati",
    "lq_data": "indirect.riccati",
    "riccati_sweep": "indirect.riccati",
    "simulate_closed_loop": "indirect.riccati",
    "solve_riccati": "indirect.riccati",
    "IndirectMultipleShooting": "indirect.shooting_methods",
    "ShootingOptions": "indirect.shooting_methods",
    "ShootingResult": "indirect.shooting",
    "ShootingSolver": "indirect.shooting",
    "SingleShooting": "indirect.shooting_methods",
    "StartReport": "indirect.shooting",
    "solve_shooting": "indirect.shooting",
    "LAWS": "indirect.arcs_structure",
    "Arc": "indirect.arcs_structure",
    "ArcStructure": "indirect.arcs_structure",
    "TouchPoint": "indirect.arcs_structure",
    "detect_arc_structure": "indirect.arcs_structure",
    "Junction": "indirect.multiarc",
    "MultiArcOptions": "indirect.multiarc",
    "MultiArcResult": "indirect.multiarc",
    "solve_multiarc": "indirect.multiarc",
    "SingularArc": "indirect.singular",
    "singular_arc": "indirect.singular",
    "BoundaryArc": "indirect.state_constraints",
    "ConstraintOrder": "indirect.state_constraints",
    "boundary_arc": "indirect.state_constraints",
    "constraint_order": "indirect.state_constraints",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
