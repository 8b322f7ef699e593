"""The figures of Part III (`lander.studies.part3`): ascent, mission planes, controls,
Hamiltonians, the M1/M2 comparison and the fixed-duration branch."""

from __future__ import annotations

import numpy as np

from indirect.pmp import PMPSystem
from lander.output import OutputDir
from lander.studies._part3_common import (
    ASCENT_SINGULAR,
    REPORT_MISSION,
    REPORT_SENSITIVITY,
    _hamiltonian,
)
from ocp.evaluation import evaluate_on_grid
from ocp.models.planar import IU, IX

__all__ = ["make_figures"]


def make_figures(out: OutputDir, ascent_results, missions, branches, landing) -> list:
    """Draw the Part III figures into ``out``; returns their paths in page order."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    paths = [out.savefig(_ascent_figure(plt, ascent_results), "part3_ascent.png")]
    paths += [out.savefig(fig, name) for fig, name in _mission_planes(plt, missions)]
    paths.append(out.savefig(_controls_figure(plt, missions), "part3_controls.png"))
    paths.append(out.savefig(_hamiltonian_figure(plt, missions), "part3_hamiltonian.png"))
    if landing:
        paths.append(out.savefig(_comparison_figure(plt, landing), "part3_manifold_comparison.png"))
    if branches:
        paths.append(out.savefig(_branch_figure(plt, branches), "part3_duration_branch.png"))
    return paths


def _ascent_figure(plt, ascent_results):
    """Phase A: altitude, vertical velocity, thrust and S_dT of each ascent."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for vz, (prob, res) in ascent_results.items():
        tr = res.trajectory
        pmp = PMPSystem(prob, singular_controls=ASCENT_SINGULAR)
        S = evaluate_on_grid(pmp.switching, tr.t, tr.x, tr.costate, prob.parameter_values)[0]
        lab = f"v_z,sky = {vz:+g} m/s"
        axes[0, 0].plot(tr.t, tr.x[IX.pz], label=lab)
        axes[0, 1].plot(tr.t, tr.x[IX.vz], label=lab)
        axes[1, 0].plot(tr.t, tr.u[IU.dT], label=lab)
        axes[1, 1].plot(tr.t, S[0], label=lab)
    for ax, title in zip(
        axes.flat,
        ("altitude p_z [m]", "vertical velocity v_z [m/s]", "thrust deviation dT [N]", "S_dT"),
    ):
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[1, 1].axhline(0.0, color="k", lw=0.8)
    axes[1, 0].set_xlabel("t [s]")
    axes[1, 1].set_xlabel("t [s]")
    axes[0, 0].legend()
    fig.suptitle("Part III-A: minimum-time ascent (bang-bang thrust, one switch)")
    return fig


def _mission_planes(plt, missions):
    """Each mission in the (p_x, p_z) plane with its attitude: (figure, file name)."""
    for manifold, (_mp, res) in missions.items():
        if res.trajectory is None:
            continue
        tr = res.trajectory
        fig, ax = plt.subplots(figsize=(6, 6))
        ax.plot(tr.x[IX.px], tr.x[IX.pz], "k-", lw=1)
        idx = np.linspace(0, tr.t.size - 1, 25).astype(int)
        th = tr.x[IX.theta, idx]
        # Body axis (thrust direction) of the planar lander: (-sin theta, cos theta).
        ax.quiver(
            tr.x[IX.px, idx],
            tr.x[IX.pz, idx],
            -np.sin(th),
            np.cos(th),
            color="tab:red",
            scale=20,
            width=0.004,
            label="attitude (body axis)",
        )
        if manifold == "platform":
            a = np.linspace(0, np.pi, 200)
            ax.plot(5.0 * np.cos(a), 5.0 * np.sin(a), "b:", label="platform r = 5 m")
        ax.axhline(0.0, color="brown", lw=1)
        ax.set_xlabel("p_x [m]")
        ax.set_ylabel("p_z [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(loc="upper right")
        ax.set_title(f"Mission plane, {manifold} ({'M1' if manifold == 'flat' else 'M2'})")
        yield fig, f"part3_mission_plane_{manifold}.png"


def _controls_figure(plt, missions):
    """dT and tau of each mission, the phase handoff dotted."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for manifold, (_mp, res) in missions.items():
        if res.trajectory is None:
            continue
        tr = res.trajectory
        axes[0].plot(tr.t, tr.u[IU.dT], label=manifold)
        axes[1].plot(tr.t, tr.u[IU.tau], label=manifold)
        if len(res.phase_start_times) > 1:
            for ax in axes:
                ax.axvline(res.phase_start_times[1], color="k", ls=":", lw=1)
    axes[0].set_ylabel("dT [N]")
    axes[1].set_ylabel("tau [N m]")
    lo, hi = axes[1].get_ylim()
    axes[1].set_ylim(min(lo, -1.0), max(hi, 1.0))  # tau = 0 to rounding: no magnified noise
    axes[1].set_xlabel("mission time [s] (dotted: Phase A/B handoff)")
    axes[0].legend()
    fig.suptitle("Part III: control histories")
    return fig


def _hamiltonian_figure(plt, missions):
    """|H| along each phase of each mission (free time: H = 0)."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for manifold, (mp, res) in missions.items():
        if len(res.phases) < 2 or res.phases[1].trajectory is None:
            continue
        ph_a, ph_b = res.phases
        H_a = _hamiltonian(mp.phases[0], ph_a, ASCENT_SINGULAR)
        prob_b = mp.phases[1].with_initial_state(ph_a.trajectory.x[:, -1])
        H_b = _hamiltonian(prob_b, ph_b)
        t_b = ph_b.trajectory.t + res.phase_start_times[1]
        ax.semilogy(ph_a.trajectory.t, np.abs(H_a) + 1e-17, label=f"|H_A| ({manifold})")
        ax.semilogy(t_b, np.abs(H_b) + 1e-17, label=f"|H_B| ({manifold})")
        ax.axvline(res.phase_start_times[1], color="k", ls=":", lw=1)
    ax.set_xlabel("mission time [s]")
    ax.set_ylabel("|H|")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("Hamiltonian along each phase (both free-time: H = 0)")
    return fig


def _comparison_figure(plt, landing):
    """M1 against M2, ours beside the report, metric by metric."""
    metrics = (
        ("mission_time", "mission time t_f [s]"),
        ("phase_b_duration", "Phase B duration [s]"),
        ("control_energy", "Phase B energy"),
        ("terminal_sensitivity", "worst terminal residual\n(handoff +-0.05)"),
    )
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.6))
    for ax, (key, label) in zip(axes, metrics):
        names = [m for m in ("flat", "platform") if key in landing.get(m, {})]
        ours = [landing[m][key] for m in names]
        xs = np.arange(len(names))
        ax.bar(xs - 0.2, ours, 0.4, label="ours (cheapest feasible)")
        rep_key = {"mission_time": "mission_time", "control_energy": "control_energy"}
        if key in rep_key:
            ax.bar(xs + 0.2, [REPORT_MISSION[m][key] for m in names], 0.4, label="report")
        elif key == "terminal_sensitivity":
            ax.bar(xs + 0.2, [REPORT_SENSITIVITY[m] for m in names], 0.4, label="report")
            ax.set_yscale("log")
        ax.set_xticks(xs, ["M1 flat", "M2 platform"][: len(names)])
        ax.set_title(label, fontsize=10)
    axes[0].legend(fontsize=8)
    fig.suptitle("M1 vs M2 (the report's M2 is a costlier extremal; see the table notes)")
    fig.tight_layout()
    return fig


def _branch_figure(plt, branches):
    """J*(T) and H(T) along each fixed-duration branch, the free-time extremals circled."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for manifold, (branch, entry, extra) in branches.items():
        if not branch:
            continue
        T = [p["duration"] for p in branch]
        (line,) = axes[0].plot(T, [p["cost"] for p in branch], ".-", label=manifold)
        below = [p for p in branch if p["min_altitude"] < 0]
        if below:
            axes[0].plot(
                [p["duration"] for p in below],
                [p["cost"] for p in below],
                "x",
                color="k",
                label="goes below ground" if manifold == "flat" else None,
            )
        axes[1].plot(T, [p["hamiltonian_T"] for p in branch], ".-", color=line.get_color())
        pts = [(entry["phase_b_duration"], entry["phase_b_cost"])] + [
            (sm["phase_b_duration"], sm["phase_b_cost"]) for _, sm in extra
        ]
        axes[0].plot(*zip(*pts), "o", mfc="none", ms=10, color=line.get_color())
    axes[0].set_ylabel("J*(T) of the fixed-duration landing")
    axes[1].set_ylabel("H(T)  (= dJ*/dT)")
    axes[1].axhline(0.0, color="k", lw=0.8)
    axes[1].set_xlabel("Phase B duration T [s] (circles: free-time extremals, H = 0)")
    axes[0].legend()
    axes[0].grid(alpha=0.3)
    axes[1].grid(alpha=0.3)
    fig.suptitle("Phase B: free-time extremals are the zeros of H(T)")
    return fig
