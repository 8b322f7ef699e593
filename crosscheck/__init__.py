"""crosscheck: certify each answer by the other.

Costates recovered from NLP, SOCP and SCP multipliers (`recover_costate`, `socp_costate`,
`scp_costate`), the PMP certificate (`certify`), comparisons (`compare_trajectories`,
`switching_times`), feasibility (`feasibility`) and an independent minimum-of-H check
(`minimality`), and the whole crosscheck of a problem: solved directly and indirectly, every
solution certified and the two compared (`crosscheck_ocp` for any optimal control problem,
`crosscheck_landing` for a convex powered descent, LCVX against the NLP). Costate convention:
minimisation, ``H = L + p^T f``, ``p = dV/dx``.

The application (the ``lander`` command, the catalogue, the seed studies, the HTML report,
campaigns) is the `lander` package above this one; nothing here imports it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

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
    "Kind": "crosscheck.registry",
    "METHODS": "crosscheck.registry",
    "Method": "crosscheck.registry",
    "DirectMethod": "crosscheck.registry",
    "register": "crosscheck.registry",
    "method_of": "crosscheck.methods",
    "MethodRun": "crosscheck.pipeline",
    "ProblemReport": "crosscheck.pipeline",
    "crosscheck_ocp": "crosscheck.pipeline",
    "crosscheck_landing": "crosscheck.landing",
    "CEILING": "crosscheck.verdict",
    "Verdict": "crosscheck.verdict",
    "compare": "crosscheck.comparison",
    "ConstraintViolation": "crosscheck.violations",
    "Feasibility": "crosscheck.violations",
    "feasibility": "crosscheck.violations",
    "Minimality": "crosscheck.hamiltonian_minimum",
    "minimality": "crosscheck.hamiltonian_minimum",
    "compare_on_free_arcs": "crosscheck.boundary_arcs",
    "high_order_boundary_arcs": "crosscheck.boundary_arcs",
    "JumpComparison": "crosscheck.arcs",
    "arc_structure": "crosscheck.arcs",
    "certify_multiarc": "crosscheck.arcs",
    "compare_jumps": "crosscheck.arcs",
    "compare_multiarc": "crosscheck.arcs",
    "costate_gap_by_arcs": "crosscheck.arcs",
    "jump_check": "crosscheck.arcs",
    "junction_impulses": "crosscheck.arcs",
    "refine_singular_junctions": "crosscheck.arcs",
    "solve_direct_on_arcs": "crosscheck.arcs",
    "solve_scp_on_arcs": "crosscheck.scp_arcs",
    "bang_switch_times": "crosscheck.scp_arcs",
    "solve_indirect_from_direct": "crosscheck.arcs",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())

# the real types for a type checker: the lazy __getattr__ is typed `object`
if TYPE_CHECKING:
    from crosscheck.arcs import (
        JumpComparison,
        arc_structure,
        certify_multiarc,
        compare_jumps,
        compare_multiarc,
        costate_gap_by_arcs,
        jump_check,
        junction_impulses,
        refine_singular_junctions,
        solve_direct_on_arcs,
        solve_indirect_from_direct,
    )
    from crosscheck.boundary_arcs import compare_on_free_arcs, high_order_boundary_arcs
    from crosscheck.certificate import Certificate, Check, certify
    from crosscheck.comparison import (
        Comparison,
        compare,
        compare_trajectories,
        relative_gap,
        switching_times,
    )
    from crosscheck.convex import glide_slope_multiarc, socp_costate, thrust_switches
    from crosscheck.costate import RecoveredCostate, recover_costate
    from crosscheck.hamiltonian_minimum import Minimality, minimality
    from crosscheck.landing import crosscheck_landing
    from crosscheck.methods import method_of
    from crosscheck.pipeline import MethodRun, ProblemReport, crosscheck_ocp
    from crosscheck.registry import METHODS, DirectMethod, Kind, Method, register
    from crosscheck.scp import scp_costate
    from crosscheck.scp_arcs import bang_switch_times, solve_scp_on_arcs
    from crosscheck.verdict import CEILING, Verdict
    from crosscheck.violations import ConstraintViolation, Feasibility, feasibility
