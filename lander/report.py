"""Figures and a self-contained HTML page for ``lander crosscheck --report DIR``."""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from crosscheck.arcs import arc_structure  # noqa: E402
from crosscheck.comparison import switching_times  # noqa: E402
from crosscheck.residuals import DESCRIPTIONS  # noqa: E402
from guidance.convex.scp.result import ScpResult  # noqa: E402
from lander.plots import (  # noqa: E402
    arcs_figure,
    controls_figure,
    floor_span,
    line_styles,
    panel_grid,
    panel_title,
    states_figure,
)
from lander.scp_plots import scp_convergence_figure  # noqa: E402
from ocp.evaluation import evaluate_on_grid  # noqa: E402

if TYPE_CHECKING:
    from crosscheck.pipeline import ProblemReport

__all__ = ["problem_figures", "html_page"]


def _png(fig, close: bool = True) -> str:
    """The figure as a base64 PNG, rendered once.

    The layouts are fixed in inches (`lander.plots.panel_grid`), so no
    ``bbox_inches="tight"`` (which draws the figure twice) is needed; 80 dpi is the page's
    display resolution of a 1100 px wide column; zlib level 1 encodes about 3x faster
    than the default 6 for ~15 % more bytes.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, pil_kwargs={"compress_level": 1})
    if close:
        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _single_panel():
    fig, axes = panel_grid(1, 1, panel=(5.2, 2.1), title=False, left=0.75)
    return fig, axes[0, 0]


def _runs_with_costate(runs):
    return {
        k: r
        for k, r in runs.items()
        if r.trajectory is not None and r.trajectory.costate is not None
    }


def problem_figures(report: ProblemReport) -> list[tuple[str, str]]:
    """Draw the report's figures for every phase of one crosschecked problem.

    Costates, H(t), switching functions, states and controls, and the convergence of any SCP
    run (cost, violation, trust region per iteration). The state-panel figure is drawn once
    per call and redrawn in place for the states and every later phase with as many states
    (`states_figure(reuse=...)`).

    Parameters
    ----------
    report : ProblemReport
        A full report (with its phases' solutions), as `lander.runner.crosscheck_problem`
        returns it.

    Returns
    -------
    list of (str, str)
        (caption, base64-encoded PNG) per figure, in page order.
    """
    out = []
    panels = None
    for name, problem, all_runs in report.phases:
        runs = _runs_with_costate(all_runs)
        scp = {
            k: r.result
            for k, r in all_runs.items()
            if isinstance(r.result, ScpResult) and r.result.history
        }
        if scp:  # a failed SCP solve has no costate, yet its history says why it failed
            fig = scp_convergence_figure(scp, f"{name}: successive convexification")
            out.append((f"{name}: SCP convergence", _png(fig)))
        if not runs:
            continue
        trajs = {k: r.trajectory for k, r in runs.items()}
        styles = {k: ("-" if r.recovered is None else "--") for k, r in runs.items()}
        panels = states_figure(
            trajs, f"{name}: costates, indirect (solid) vs recovered from the NLP duals (dashed)",
            field="costate", styles=styles, reuse=panels,
        )  # fmt: skip
        out.append((f"{name}: costates", _png(panels, close=False)))

        pmp = report.pmp(name, problem)
        out.append((f"{name}: Hamiltonian", _hamiltonian_figure(name, problem, runs, pmp)))
        if pmp.structure.affine_channels or pmp.supplied_switching is not None:
            png = _switching_figure(name, problem, runs, pmp)
            out.append((f"{name}: switching functions", png))

        panels = states_figure(trajs, f"{name}: states", reuse=panels)
        out.append((f"{name}: states", _png(panels, close=False)))
        fig = controls_figure(trajs, f"{name}: controls (dotted: the control box)",
                              lower=problem.control_lower, upper=problem.control_upper,
                              hold=False)  # fmt: skip
        out.append((f"{name}: controls", _png(fig)))
        arcs = _arc_structures(problem, runs, pmp)
        if arcs:
            fig = arcs_figure(arcs, f"{name}: arc structure, read off each direct solution "
                              "and solved indirectly")  # fmt: skip
            out.append((f"{name}: arc structure", _png(fig)))
    if panels is not None:
        plt.close(panels)
    return out


def _hamiltonian_figure(name: str, problem, runs: dict, pmp) -> str:
    """H(t) along each solution (a base64 PNG); flat to round-off when H is constant."""
    fig, ax = _single_panel()
    pv = problem.parameter_values
    kwargs = line_styles(list(runs))
    scale = 0.0
    for label, run in runs.items():
        tr = run.trajectory
        H = evaluate_on_grid(pmp.H, tr.t, tr.x, tr.u, tr.costate, pv)[0].ravel()
        ax.plot(tr.t, H, **kwargs[label])
        scale = max(scale, float(np.max(np.abs(H), initial=0.0)))
    floor_span(ax, max(scale, 1e-12), relative=1e-6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("H [J/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    panel_title(ax, f"{name}: Hamiltonian along each solution", 10, "center")
    return _png(fig)


def _switching_figure(name: str, problem, runs: dict, pmp) -> str:
    """The switching functions along each solution, the switches found dotted (base64 PNG)."""
    fig, ax = _single_panel()
    pv = problem.parameter_values
    kwargs = line_styles(list(runs))
    for label, run in runs.items():
        tr = run.trajectory
        if pmp.supplied_switching is not None:  # a SwitchedMinimiser's one S
            S = evaluate_on_grid(pmp.supplied_switching, tr.t, tr.x, tr.costate, pv)[0]
            ax.plot(tr.t, S[0], **dict(kwargs[label], label=f"{label}: S"))
            continue
        S = evaluate_on_grid(pmp.switching, tr.t, tr.x, tr.costate, pv)[0]
        for j, ch in enumerate(pmp.structure.affine_channels):
            cname = tr.control_names[ch] if tr.control_names else f"u{ch}"
            style = dict(kwargs[label], label=f"{label}: S_{cname}")
            ax.plot(tr.t, S[j], **style)
        sw = switching_times(problem, tr, pmp)
        for ts in sw.values():
            for t_s in ts:
                ax.axvline(t_s, color="k", ls=":", lw=0.8)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("S = dH/du [J/(s unit of u)]", fontsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    panel_title(ax, f"{name}: switching functions (dotted: switches found)", 10, "center")
    return _png(fig)


def _arc_structures(problem, runs, pmp) -> dict:
    """The solved multi-arc structure and the one read off each direct run (if any), with the
    phase's minimiser (a supplied one for a control set that is not a box)."""
    solved = {k: r.result.structure for k, r in runs.items() if hasattr(r.result, "structure")}
    if not solved:
        return {}
    read = {f"{k} (read)": arc_structure(problem, r.result, recovered=r.recovered,
                                         minimiser=pmp.minimiser)
            for k, r in runs.items() if r.recovered is not None}  # fmt: skip
    return {**read, **{f"{k} (solved)": s for k, s in solved.items()}}


_CLASS = {"pass": "pass", "fail": "fail", "inconclusive": "inconclusive"}
_SHOWN = {"pass": "pass", "fail": "FAIL", "inconclusive": "INCONCLUSIVE"}

# What each comparison check measures (the PMP conditions' residuals are in
# `crosscheck.residuals.DESCRIPTIONS`), shown in the page's legend of checks.
_COMPARISONS = {
    "solved": "the solve must succeed (1 when it did not)",
    "cost_gap": "|J_a - J_b| / max(|J_a|, |J_b|): the two solutions' costs",
    "final_time_gap": "|tf_a - tf_b| / max(tf_a, tf_b): the two solutions' final times",
    "switch_times": "max |t_s,a - t_s,b| / tf over the bang-bang switches of both solutions",
    "costate_error": "max_t |p_a - p_b| / max|p|, per component, outside jump windows",
    "jump_multipliers": "a state constraint's costate jumps: the indirect multipliers "
    "against the direct solution's path impulses",
    "thrust_structure": "the thrust pattern (max-min-max) read off both costates must match",
    "touch_times": "|t_touch - t_node| / tf: a state constraint's touch point against the "
    "reference's active node",
    "jump_sign": "max(0, -eta): a state constraint's jump multipliers must be >= 0",
}
_TOLERANCES = (
    "Every tolerance is measured on the solution itself, never modelled from an order and a "
    "step: a direct (or SCP) solution is solved again on half the intervals, and a residual "
    "of the fine solution is predicted from the coarse one as r_N = r_{N/2} 2^-q (q its "
    "order for that condition) times a margin of 2, while a compared quantity is in error by "
    "its Richardson estimate |y_N - y_{N/2}| / (2^q - 1). Shooting, Riccati and solve_bvp get "
    "10 x (solver tolerance + their own error estimate + the certificate's quadrature error). "
    "A tolerance above the ceiling of 2e-2 could hide a costate off by a few per cent: such a "
    "check is INCONCLUSIVE, never pass. Each check's 'tolerance from' column says which "
    "measurement it came from."
)
# What a reader should know to read each kind of figure (matched on the caption's ending).
_FIGURE_NOTES = {
    "costates": "Costates p = dV/dx in J per unit of the state (J: the cost's unit). Where "
    "the solutions agree the lines overlap: the widest is drawn first, each later one "
    "thinner, dashed or dotted, with its own markers. A component that is zero to "
    "round-off is drawn flat, not zoomed into its 1e-15 noise.",
    "Hamiltonian": "H = L + p^T f along each solution. An autonomous problem keeps H "
    "constant; a free final time needs H(tf) = 0. Radau's costate at the collocation points "
    "is accurate to the degree d, with an error that depends on each point's place in its "
    "segment: H evaluated node by node then shows a sawtooth of one segment's period, of "
    "size O(h^d), which the hamiltonian_constant check measures against the same solve on "
    "half the intervals.",
    "switching functions": "S = dH/du of each control that enters H linearly (or the "
    "switching function of a supplied minimiser, such as the landing's thrust annulus): the "
    "control takes its upper law where S < 0 and its lower law where S > 0; dotted lines are "
    "the switches found.",
    "states": "The states in their own units, every solution on one panel per state.",
    "controls": "The controls in their own units, with the control box dotted.",
    "arc structure": "Bang, singular, interior and boundary arcs and touch points, read off "
    "each direct solution and then solved exactly by multi-arc shooting.",
    "SCP convergence": "Cost, constraint violation and trust region per iteration of "
    "successive convexification.",
}


def _anchor(problem: str) -> str:
    return "p-" + "".join(ch if ch.isalnum() else "-" for ch in problem)


def _figure_note(caption: str) -> str:
    return next((note for key, note in _FIGURE_NOTES.items() if caption.endswith(key)), "")


def _legend_of_checks(reports) -> str:
    """The checks the page shows, each with what it measures, and how tolerances are set."""
    esc = html.escape
    names = list(dict.fromkeys(c.name.rsplit(".", 1)[-1] for rep in reports for c in rep.checks))
    rows = "".join(
        f"<tr><td class='src'>{esc(n)}</td><td class='src'>"
        f"{esc(DESCRIPTIONS.get(n) or _COMPARISONS.get(n, ''))}</td></tr>"
        for n in names
    )
    return (
        "<details><summary>What each check measures, and where its tolerance comes from"
        f"</summary><p>{esc(_TOLERANCES)}</p><table><tr><th>check</th><th>value (relative)"
        f"</th></tr>{rows}</table></details>"
    )


def html_page(
    reports: Sequence[ProblemReport], summary_rows: Sequence[Sequence], columns: Sequence[str]
) -> str:
    """Write the whole HTML report of a crosscheck run as one self-contained page.

    The verdicts at a glance, the summary table linking to each problem, what each check
    means, then per problem its checks and figures. Each check shows its value, its
    tolerance, where the tolerance came from and its verdict (pass, FAIL, INCONCLUSIVE), each
    verdict with its own colour and badge.

    Parameters
    ----------
    reports : sequence of ProblemReport
        One per problem; a detached report's own ``figures`` are shown, else they are drawn
        (`problem_figures`).
    summary_rows : sequence of sequence
        The summary table's rows (the problem's name first, then one cell per column), one
        per problem, in ``reports`` order.
    columns : sequence of str
        The summary table's columns, in order.

    Returns
    -------
    str
        The HTML document.
    """
    esc = html.escape
    # the summary's verdict right after the problem, not past the right edge of the window;
    # its cells wrap, so the table fits the page (and scrolls inside it if it cannot)
    order = list(range(len(columns)))
    if "verdict" in columns[1:]:
        order.remove(columns.index("verdict"))
        order.insert(1, columns.index("verdict"))
    counts = {v: sum(c.verdict.value == v for rep in reports for c in rep.checks)
              for v in _CLASS}  # fmt: skip
    badges = " ".join(
        f"<span class='badge {_CLASS[v]}'>{counts[v]} {_SHOWN[v]}</span>" for v in _CLASS
    )
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>lander crosscheck</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:"
        "collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right;"
        "white-space:nowrap}td.src{text-align:left;font-size:11px;white-space:normal}"
        ".fail{background:#fdd}.pass{background:#dfd}.inconclusive{background:#ffe9a8}"
        ".badge{display:inline-block;padding:2px 10px;border-radius:10px;font-weight:bold;"
        "border:1px solid #999}p.note{font-size:12px;color:#444;max-width:900px}"
        "img{max-width:100%}div.scroll{max-width:100%;overflow-x:auto}"
        "table.summary td,table.summary th{white-space:normal}</style></head><body>",
        "<h1>lander crosscheck</h1>",
        f"<p>Checks: {badges}</p>",
        "<p>Each problem solved indirectly (PMP) and directly (NLP), each solution certified "
        "by the PMP conditions and compared with the other. Costates of direct solutions are "
        "recovered from the NLP multipliers. Every tolerance is a measured error (a second "
        "solve on half the intervals, or the solver's own estimate); a check whose tolerance "
        "exceeds the ceiling is INCONCLUSIVE, never pass.</p>"
        "<div class='scroll'><table class='summary'><tr>",
        "".join(f"<th>{esc(columns[k])}</th>" for k in order),
        "</tr>",
    ]
    for rep, row in zip(reports, summary_rows):
        cls = _CLASS[rep.verdict.value]
        cells = [f"<td><a href='#{_anchor(rep.problem)}'>{esc(str(row[0]))}</a></td>"]
        cells += [f"<td>{esc(str(row[k]))}</td>" for k in order[1:]]
        parts.append(f"<tr class='{cls}'>" + "".join(cells) + "</tr>")
    parts.append("</table></div>")
    parts.append(_legend_of_checks(reports))
    for rep in reports:
        parts += _problem_section(rep)
    parts.append("</body></html>")
    return "\n".join(parts)


def _problem_section(rep: ProblemReport) -> list[str]:
    """One problem's part of the page: its verdict, methods, checks and figures."""
    esc = html.escape
    parts: list[str] = []
    v = rep.verdict.value
    parts.append(
        f"<h2 id='{_anchor(rep.problem)}'>{esc(rep.problem)} ({esc(rep.kind)}): "
        f"<span class='badge {_CLASS[v]}'>{_SHOWN[v]}</span></h2>"
    )
    parts.append("<table><tr><th>method</th><th>status</th><th>cost</th><th>final time</th>"
                 "<th>solve time [s]</th></tr>")  # fmt: skip
    for name, m in rep.methods.items():
        cost = "-" if m.cost is None else f"{m.cost:.10g}"
        parts.append(
            f"<tr><td>{esc(name)}</td><td>{esc(m.status)}</td><td>{cost}</td>"
            f"<td>{(m.final_time or 0):.6g}</td><td>{m.solve_time:.3f}</td></tr>"
        )
    parts.append("</table><p></p><div class='scroll'><table><tr><th>check</th><th>method</th>"
                 "<th>value</th><th>tolerance</th><th>tolerance from</th><th>verdict</th>"
                 "</tr>")  # fmt: skip
    for c in rep.checks:
        v = c.verdict.value
        parts.append(
            f"<tr class='{_CLASS[v]}'><td>{esc(c.name)}</td><td>{esc(c.method)}</td>"
            f"<td>{c.value:.3e}</td><td>{c.tolerance:.3e}</td>"
            f"<td class='src'>{esc(c.tolerance_source)}</td><td>{_SHOWN[v]}</td></tr>"
        )
    parts.append("</table></div>")
    shown = rep.figures if rep.figures is not None else problem_figures(rep)
    for caption, png in shown:
        note = _figure_note(caption)
        parts.append(f"<h3>{esc(caption)}</h3>"
                     + (f"<p class='note'>{esc(note)}</p>" if note else "")
                     + f"<img src='data:image/png;base64,{png}'>")  # fmt: skip
    return parts
