"""Figures and a self-contained HTML page for ``lander crosscheck --report DIR``."""

from __future__ import annotations

import base64
import html
import io

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402

from crosscheck.comparison import switching_times  # noqa: E402
from crosscheck.plots import arcs_figure, panel_grid, panel_title, states_figure  # noqa: E402
from indirect import evaluate_on_grid  # noqa: E402

__all__ = ["problem_figures", "html_page"]


def _png(fig, close: bool = True) -> str:
    """The figure as a base64 PNG, rendered once.

    The layouts are fixed in inches (`crosscheck.plots.panel_grid`), so no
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


def problem_figures(report) -> list[tuple[str, str]]:
    """(caption, base64 PNG) for each phase: costates, H(t), switching functions, states, and
    the convergence of any SCP run (cost, violation, trust region per iteration).

    The state-panel figure is drawn once per call and redrawn in place for the states and
    every later phase with as many states (`states_figure(reuse=...)`).
    """
    from crosscheck.scp import is_scp

    out = []
    panels = None
    for name, problem, all_runs in report.phases:
        runs = _runs_with_costate(all_runs)
        scp = {k: r.result for k, r in all_runs.items() if is_scp(r.result) and r.result.history}
        if scp:  # a failed SCP solve has no costate, yet its history says why it failed
            from crosscheck.scp_plots import scp_convergence_figure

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

        fig, ax = _single_panel()
        pmp = report.pmp(name, problem)
        pv = problem.parameter_values
        for label, run in runs.items():
            tr = run.trajectory
            H = evaluate_on_grid(pmp.H, tr.t, tr.x, tr.u, tr.costate, pv)[0].ravel()
            ax.plot(tr.t, H, label=label)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("H")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        panel_title(ax, f"{name}: Hamiltonian along each solution", 10, "center")
        out.append((f"{name}: Hamiltonian", _png(fig)))

        if pmp.structure.affine_channels:
            fig, ax = _single_panel()
            for label, run in runs.items():
                tr = run.trajectory
                S = evaluate_on_grid(pmp.switching, tr.t, tr.x, tr.costate, pv)[0]
                for k, ch in enumerate(pmp.structure.affine_channels):
                    cname = tr.control_names[ch] if tr.control_names else f"u{ch}"
                    ax.plot(tr.t, S[k], label=f"{label}: S_{cname}")
                sw = switching_times(problem, tr, pmp)
                for ts in sw.values():
                    for t_s in ts:
                        ax.axvline(t_s, color="k", ls=":", lw=0.8)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            panel_title(ax, f"{name}: switching functions (dotted: switches found)", 10, "center")
            out.append((f"{name}: switching functions", _png(fig)))

        panels = states_figure(trajs, f"{name}: states", reuse=panels)
        out.append((f"{name}: states", _png(panels, close=False)))
        arcs = _arc_structures(problem, runs)
        if arcs:
            fig = arcs_figure(arcs, f"{name}: arc structure, read off each direct solution "
                              "and solved indirectly")  # fmt: skip
            out.append((f"{name}: arc structure", _png(fig)))
    if panels is not None:
        plt.close(panels)
    return out


def _arc_structures(problem, runs) -> dict:
    """The solved multi-arc structure and the one read off each direct run (if any)."""
    from crosscheck.arcs import arc_structure

    solved = {k: r.result.structure for k, r in runs.items() if hasattr(r.result, "structure")}
    if not solved:
        return {}
    read = {f"{k} (read)": arc_structure(problem, r.result, recovered=r.recovered)
            for k, r in runs.items() if r.recovered is not None}  # fmt: skip
    return {**read, **{f"{k} (solved)": s for k, s in solved.items()}}


_CLASS = {"pass": "pass", "fail": "fail", "inconclusive": "inconclusive"}
_SHOWN = {"pass": "pass", "fail": "FAIL", "inconclusive": "INCONCLUSIVE"}


def html_page(reports, summary_rows, columns) -> str:
    """One self-contained page: the summary table, then per problem its checks and figures.

    Each check shows its value, its tolerance, where the tolerance came from and its verdict
    (pass, FAIL, INCONCLUSIVE), each verdict with its own colour.
    """
    esc = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>lander crosscheck</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:"
        "collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}"
        "td.src{text-align:left;font-size:11px}"
        ".fail{background:#fdd}.pass{background:#dfd}.inconclusive{background:#ffe9a8}"
        "img{max-width:100%}</style></head><body>",
        "<h1>lander crosscheck</h1><p>Each problem solved indirectly (PMP) and directly (NLP), "
        "each solution certified by the PMP conditions and compared with the other. Costates "
        "of direct solutions are recovered from the NLP multipliers. Every tolerance is a "
        "measured error (a second solve on half the intervals, or the solver's own estimate); "
        "a check whose tolerance exceeds the ceiling is INCONCLUSIVE, never pass.</p><table><tr>",
        "".join(f"<th>{esc(c)}</th>" for c in columns),
        "</tr>",
    ]
    for rep, row in zip(reports, summary_rows):
        cls = _CLASS[rep.verdict.value]
        parts.append(
            f"<tr class='{cls}'>" + "".join(f"<td>{esc(str(v))}</td>" for v in row) + "</tr>"
        )
    parts.append("</table>")
    for rep in reports:
        verdict = _SHOWN[rep.verdict.value]
        parts.append(f"<h2>{esc(rep.problem)} ({esc(rep.kind)}): {verdict}</h2>")
        parts.append("<table><tr><th>method</th><th>status</th><th>cost</th><th>final time</th>"
                     "<th>solve time [s]</th></tr>")  # fmt: skip
        for name, m in rep.methods.items():
            cost = "-" if m.cost is None else f"{m.cost:.10g}"
            parts.append(
                f"<tr><td>{esc(name)}</td><td>{esc(m.status)}</td><td>{cost}</td>"
                f"<td>{(m.final_time or 0):.6g}</td><td>{m.solve_time:.3f}</td></tr>"
            )
        parts.append("</table><p></p><table><tr><th>check</th><th>method</th><th>value</th>"
                     "<th>tolerance</th><th>tolerance from</th><th>verdict</th></tr>")  # fmt: skip
        for c in rep.checks:
            v = c.verdict.value
            parts.append(
                f"<tr class='{_CLASS[v]}'><td>{esc(c.name)}</td><td>{esc(c.method)}</td>"
                f"<td>{c.value:.3e}</td><td>{c.tolerance:.3e}</td>"
                f"<td class='src'>{esc(c.tolerance_source)}</td><td>{_SHOWN[v]}</td></tr>"
            )
        parts.append("</table>")
        shown = rep.figures if rep.figures is not None else problem_figures(rep)
        for caption, png in shown:
            parts.append(f"<h3>{esc(caption)}</h3><img src='data:image/png;base64,{png}'>")
    parts.append("</body></html>")
    return "\n".join(parts)
