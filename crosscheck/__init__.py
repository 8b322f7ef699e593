"""crosscheck: certify each answer by the other.

Costates recovered from NLP, SOCP and SCP multipliers (`recover_costate`, `socp_costate`,
`scp_costate`), the PMP certificate (`certify`), comparisons (`compare_trajectories`,
`switching_times`), feasibility (`feasibility`) and an independent minimum-of-H check
(`minimality`), the problem catalogue, and the crosscheck of a catalogue problem
(`crosscheck_problem`, the engine of ``lander crosscheck``). Costate convention:
minimisation, ``H = L + p^T f``, ``p = dV/dx``.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "Certificate": "crosscheck.certificate",
    "Check": "crosscheck.certificate",
    "certify": "crosscheck.certificate",
    "Comparison": "crosscheck.comparison",
    "compare_trajectories": "crosscheck.comparison",
    "relative_gap": "crosscheck.comparison",
    "switching_times": "crosscheck.comparison",
    "socp_costate": "crosscheck.convex",
    "scp_costate": "crosscheck.scp",
    "thrust_switches": "crosscheck.convex",
    "glide_slope_multiarc": "crosscheck.convex",
    "RecoveredCostate": "crosscheck.costate",
    "recover_costate": "crosscheck.costate",
    "MethodRun": "crosscheck.runner",
    "ProblemReport": "crosscheck.runner",
    "crosscheck_problem": "crosscheck.runner",
    "CEILING": "crosscheck.verdict",
    "Verdict": "crosscheck.verdict",
    "compare": "crosscheck.comparison",
    "ConstraintViolation": "crosscheck.violations",
    "Feasibility": "crosscheck.violations",
    "feasibility": "crosscheck.violations",
    "Minimality": "crosscheck.hamiltonian_minimum",
    "minimality": "crosscheck.hamiltonian_minimum",
    "JumpComparison": "crosscheck.arcs",
    "arc_structure": "crosscheck.arcs",
    "certify_multiarc": "crosscheck.arcs",
    "compare_jumps": "crosscheck.arcs",
    "compare_multiarc": "crosscheck.arcs",
    "costate_gap_by_arcs": "crosscheck.arcs",
    "jump_check": "crosscheck.arcs",
    "junction_impulses": "crosscheck.arcs",
    "solve_direct_on_arcs": "crosscheck.arcs",
    "solve_indirect_from_direct": "crosscheck.arcs",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
