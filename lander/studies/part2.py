"""Part II of the seed report: LQ-optimal tracking of the Part I trajectory.

The textbook optimal tracker (feedback plus feedforward from the backward s-equation) is what
we implement. The report's printed tracker numbers (1041, 92 N, 29.6 N m, 1.38) are reproduced
exactly by a different, non-optimal law, ``u = -K (x - x_ref) - u_ff``: feedback on the error
and the feedforward with the wrong sign. We show both, the optimal one as ours.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from indirect.pmp import PMPSystem
from indirect.riccati import riccati_sweep, simulate_closed_loop, solve_riccati
from lander import plots
from lander.studies import StudyResult, Table, failure, solved_trajectory
from lander.studies._quadrature import held_cost, held_integral, quadratic_form
from ocp.evaluation import evaluate_on_grid, integrate
from ocp.models import IU, IX
from ocp.seed import (
    COST_PRESETS,
    SEED_HORIZON,
    SEED_POINTS,
    TRACKING_HOVER_ALTITUDE,
    TRACKING_X0,
    regulation_problem,
    tracking_problem,
)
from ocp.trajectory import Trajectory

PART = "part2"
TITLE = "Part II: LQ-optimal tracking of the Part I trajectory"

# Source: seed report, Section V, "Analysis" and "Robustness" paragraphs.
REPORT: dict[str, Any] = {
    "reference_control_energy": 86.0,
    "tracker_control_energy": 1041.0,
    "peak_thrust_deviation": 92.0,
    "initial_torque": 29.6,
    "terminal_error_norm": 1.38,
    "initial_error_norm": 19.9,
    "stationarity_residual": 1.1e-14,
    "offset_slope": 1.18,
    # Source: seed report, Section V, "Robustness": "+104 N headroom to T_max"; with noise of
    # level sigma on the reference, ||e(tf)|| 1.38 -> 1.50 and J ~3150 -> ~6810 for
    # sigma 0 -> 0.30.
    "thrust_headroom": 104.0,
    "noise_terminal_error": (1.38, 1.50),
    "noise_cost": (3150.0, 6810.0),
}
OFFSET_SCALES = tuple(np.linspace(0.0, 2.0, 9))
NOISE_LEVELS = (0.0, 0.05, 0.1, 0.2, 0.3)


def _grid():
    return np.linspace(0.0, SEED_HORIZON, SEED_POINTS)


def _energy(problem, traj: Trajectory) -> float:
    """integral u^T R u dt of a held-control flight: sum h u_k^T R u_k (exact)."""
    R = np.diag(COST_PRESETS["balanced"].R)
    return held_integral(problem, traj, quadratic_form(problem, R))


def _energy_trapezoid(traj: Trajectory) -> float:
    """The report's rule: the trapezoid on the samples."""
    R = np.diag(COST_PRESETS["balanced"].R)
    return integrate(traj.t, np.einsum("it,ij,jt->t", traj.u, R, traj.u))


def _metrics(problem, traj: Trajectory, ref: Trajectory) -> dict:
    err = traj.x - ref.x
    k = int(np.argmax(np.abs(traj.u[IU.dT])))
    return {
        "control_energy": _energy(problem, traj),
        "control_energy_trapezoid": _energy_trapezoid(traj),
        "peak_thrust_deviation": float(traj.u[IU.dT, k]),
        "initial_torque": float(traj.u[IU.tau, 0]),
        "terminal_error_norm": float(np.linalg.norm(err[:, -1])),
        "initial_error_norm": float(np.linalg.norm(err[:, 0])),
        "min_altitude": float(TRACKING_HOVER_ALTITUDE + traj.x[IX.pz].min()),
    }


def report_law(sweep, reference: Trajectory):
    """The law that reproduces the report's printed tracker: u = -K (x - x_ref) - u_ff."""
    return lambda t, x: -sweep.gain(t) @ (x - reference(t)) - sweep.feedforward(t)


def run(out=None, progress=lambda s: None) -> StudyResult:
    """Run Part II: the reference plan, the optimal tracker, its robustness, the report's law.

    Parameters
    ----------
    out : OutputDir, optional
        Where the figures go (none drawn when None).
    progress : callable
        Called with one line per stage (for stderr).

    Returns
    -------
    StudyResult
        The data (``--json``), the two tables beside the report's numbers, the figures, and
        the solves that failed.
    """
    progress("part2: reference plan (Part I, balanced, hover)")
    reg = regulation_problem(trim="hover")
    ref_res = solve_riccati(reg, t_grid=_grid())
    ref = solved_trajectory("reference plan (Riccati)", ref_res, costate=True)
    problem = tracking_problem(ref)
    progress("part2: optimal tracker")
    trk = solve_riccati(problem, t_grid=_grid())
    failures = failure("reference plan (Riccati)", ref_res) + failure("tracker (Riccati)", trk)
    tr = solved_trajectory("tracker (Riccati)", trk, costate=True)
    ours = _metrics(problem, tr, ref)
    tracking_cost = held_cost(problem, tr)
    pmp = PMPSystem(problem)
    lam = _costate(tr)
    Hu = evaluate_on_grid(pmp.Hu, tr.t, tr.x, tr.u, lam, problem.parameter_values)[0]
    sweep = trk.sweep
    printed_traj, _ = simulate_closed_loop(problem, report_law(sweep, ref), _grid())
    printed = _metrics(problem, printed_traj, ref)
    progress("part2: robustness to the initial offset")
    offset = _offset_robustness(problem, sweep, ref)
    progress("part2: robustness to a corrupted reference plan")
    noise = _noise_robustness(problem, ref)
    H_ref = PMPSystem(reg).hamiltonian_along(ref.t, ref.x, _costate(ref), ref.u)
    H_trk = pmp.hamiltonian_along(tr.t, tr.x, lam, tr.u)
    found = {
        "reference_control_energy": _energy(reg, ref),
        "stationarity": float(np.abs(Hu).max()),
        "tracking_cost": tracking_cost,
    }
    data = _data(found, ours, printed, offset, noise, trk, reg, ref, H_ref, H_trk)
    tables = _tables(found, ours, printed, offset, noise, trk, problem)
    figures = [] if out is None else _figures(out, ref, tr, printed_traj, sweep, offset,
                                              noise, H_ref, H_trk)  # fmt: skip
    return StudyResult(PART, TITLE, data, tables, figures, failures=failures)


def _costate(traj: Trajectory) -> np.ndarray:
    lam = traj.costate
    assert lam is not None  # solved_trajectory(..., costate=True) checked it
    return lam


def _offset_robustness(problem, sweep, ref: Trajectory) -> dict:
    """The optimal law from scaled initial offsets: terminal error, cost, and their slope."""
    offset = TRACKING_X0 - ref.x[:, 0]
    off_term, off_cost = [], []
    for a in OFFSET_SCALES:
        p_a = problem.with_initial_state(ref.x[:, 0] + a * offset)
        tr_a, _ = simulate_closed_loop(p_a, sweep.control, _grid())
        off_term.append(float(np.linalg.norm(tr_a.x[:, -1] - ref.x[:, -1])))
        off_cost.append(held_cost(p_a, tr_a))
    slope = float(np.polyfit(OFFSET_SCALES, off_term, 1)[0])
    return {"scale": list(OFFSET_SCALES), "terminal_error": off_term, "cost": off_cost,
            "terminal_error_slope": slope}  # fmt: skip


def _noise_robustness(problem, ref: Trajectory) -> dict:
    """Both laws tracking a noise-corrupted reference, scored against the true one."""
    rng = np.random.default_rng(270)
    noise_term: list[float] = []
    noise_cost: list[float] = []
    noise_term_printed: list[float] = []
    noise_cost_printed: list[float] = []
    for sigma in NOISE_LEVELS:
        noisy = Trajectory(t=ref.t, x=ref.x + sigma * rng.standard_normal(ref.x.shape), u=ref.u)
        # rtol 1e-7: the noisy reference is rough, and a tighter sweep only crawls through it
        sw_noisy = riccati_sweep(tracking_problem(noisy), rtol=1e-7)
        for law, term, cost in (
            (sw_noisy.control, noise_term, noise_cost),
            (report_law(sw_noisy, noisy), noise_term_printed, noise_cost_printed),
        ):
            tr_n, _ = simulate_closed_loop(problem, law, _grid())
            term.append(float(np.linalg.norm(tr_n.x[:, -1] - ref.x[:, -1])))
            cost.append(held_cost(problem, tr_n))  # scored against the true reference
    return {"sigma": list(NOISE_LEVELS), "terminal_error": noise_term, "cost": noise_cost,
            "seed": 270, "report_law": {"terminal_error": noise_term_printed,
                                        "cost": noise_cost_printed}}  # fmt: skip


def _data(found, ours, printed, offset, noise, trk, reg, ref, H_ref, H_trk) -> dict:
    """The study's JSON record (``lander reproduce --json``, key ``part2``)."""
    return {
        "reference_control_energy": found["reference_control_energy"],
        "reference_control_energy_trapezoid": _energy_trapezoid(ref),
        "tracker_control_energy": ours["control_energy"],
        "peak_thrust_deviation": ours["peak_thrust_deviation"],
        "initial_torque": ours["initial_torque"],
        "terminal_error_norm": ours["terminal_error_norm"],
        "initial_error_norm": ours["initial_error_norm"],
        "min_altitude": {"reference": _metrics(reg, ref, ref)["min_altitude"],
                         "tracker": ours["min_altitude"]},  # fmt: skip
        "stationarity_residual": found["stationarity"],
        "riccati_terminal_residual": trk.stats.extra["terminal_residual"],
        "tracking_cost": {"predicted": trk.predicted_cost, "simulated": found["tracking_cost"]},
        "report_law": printed,
        "robustness_offset": offset,
        "robustness_noise": noise,
        "hamiltonian": {"reference_drift": float(np.ptp(H_ref)),
                        "tracker_range": float(np.ptp(H_trk))},
    }  # fmt: skip


def _tables(found, ours, printed, offset, noise, trk, problem) -> list[Table]:
    """The tracking table and the robustness table, each beside the report's numbers."""
    reference_energy, stationarity = found["reference_control_energy"], found["stationarity"]
    tracking_cost, slope = found["tracking_cost"], offset["terminal_error_slope"]
    off_term, off_cost = offset["terminal_error"], offset["cost"]
    noise_term, noise_cost = noise["terminal_error"], noise["cost"]
    noise_term_printed = noise["report_law"]["terminal_error"]
    noise_cost_printed = noise["report_law"]["cost"]
    lo, hi = problem.control_lower, problem.control_upper
    rows = [
        ["reference plan energy  int u'Ru dt", reference_energy, "-",
         REPORT["reference_control_energy"]],
        ["tracker energy  int u'Ru dt", ours["control_energy"], printed["control_energy"],
         REPORT["tracker_control_energy"]],
        ["  the same, trapezoid on the samples (the report's rule)",
         ours["control_energy_trapezoid"], printed["control_energy_trapezoid"],
         REPORT["tracker_control_energy"]],
        ["peak thrust deviation dT [N] (signed)", ours["peak_thrust_deviation"],
         printed["peak_thrust_deviation"], REPORT["peak_thrust_deviation"]],
        ["initial torque [N m]", ours["initial_torque"], printed["initial_torque"],
         REPORT["initial_torque"]],
        ["||e(tf)||", ours["terminal_error_norm"], printed["terminal_error_norm"],
         REPORT["terminal_error_norm"]],
        ["||e(0)||", ours["initial_error_norm"], printed["initial_error_norm"],
         REPORT["initial_error_norm"]],
        ["max ||dH/du|| (stationarity)", stationarity, "-", REPORT["stationarity_residual"]],
        ["terminal-error slope vs offset scale", slope, "-", REPORT["offset_slope"]],
    ]  # fmt: skip
    return [
        Table(
            "Part II - tracking (ours = LQ-optimal law; middle = the report's law reconstructed)",
            ["metric", "ours (optimal)", "report's law", "report"],
            rows,
            [
                "erratum: the report's equations give the optimal tracker u = -K x + u_ff; its "
                "printed numbers come from u = -K (x - x_ref) - u_ff (feedforward sign "
                "flipped), which the middle column reproduces (docs/reference/seed-notes.md)",
                f"erratum: the {REPORT['peak_thrust_deviation']:g} N peak is a thrust reduction "
                "(dT < 0); the relevant margin is the lower bound "
                f"{lo[0]:.0f} N, not the +{REPORT['thrust_headroom']:g} N "
                f"headroom (ours: +{hi[0]:.0f} N)",
                f"tracking cost J: V(0, x0) = {trk.predicted_cost:.1f} (continuous optimum), "
                f"simulated (RK4, held control) {tracking_cost:.1f}",
                "energies and costs are integrated along each flight (held control exact, the "
                "state on each RK4 step's Hermite cubic); the report's printed energies are the "
                "trapezoid rule on the samples, shown on their own row",
            ],
        ),
        Table(
            "Part II - robustness (optimal law; report's law beside it)",
            ["sweep", "value", "||e(tf)||", "J", "||e(tf)|| report's law", "J report's law"],
            [
                ["offset scale", a, e, c, "-", "-"]  # fmt: skip
                for a, e, c in zip(OFFSET_SCALES, off_term, off_cost)
            ]
            + [
                ["reference noise sigma", *row]
                for row in zip(
                    NOISE_LEVELS, noise_term, noise_cost, noise_term_printed, noise_cost_printed
                )
            ],
            [
                "report (its own law): ||e(tf)|| {:g} -> {:g}".format(
                    *REPORT["noise_terminal_error"]
                )
                + " and J {:g} -> {:g}".format(*REPORT["noise_cost"])
                + f" for sigma {NOISE_LEVELS[0]:g} -> {NOISE_LEVELS[-1]:g}",
                "the optimal law sees the reference only through the backward-integrated "
                "feedforward, which averages white noise out; the report's law also feeds "
                "the noisy reference back through -K (x - x_ref)",
            ],
        ),
    ]


def _figures(out, ref, tr, printed_traj, sweep, offset, noise, H_ref, H_trk) -> list:
    """Figures 7-15 of the report, redrawn from our solution (written to ``out``)."""
    figures = []
    figures.append(out.savefig(plots.states_figure(
        {"reference plan": ref}, "Figure 7 - Part I optimal trajectory used as the reference"),
        "part2_fig07_reference.png"))  # fmt: skip
    figures.append(out.savefig(plots.states_figure(
        {"optimal tracker": tr, "report's law": printed_traj}, "Figure 8 - tracking",
        reference=ref), "part2_fig08_tracking.png"))  # fmt: skip
    figures.append(out.savefig(plots.mission_plane(
        {"reference": ref, "optimal tracker": tr}, "Figure 9 - convergence onto the reference",
        altitude_offset=TRACKING_HOVER_ALTITUDE, ground=0.0),
        "part2_fig09_plane.png"))  # fmt: skip
    Qd = np.diag(COST_PRESETS["balanced"].Q)
    err = tr.x - ref.x
    figures.append(out.savefig(plots.series_figure(
        tr.t, {"||e||_2": np.linalg.norm(err, axis=0),
               "sqrt(e'Qe)": np.sqrt(np.einsum("it,ij,jt->t", err, Qd, err))},
        "Figure 10 - tracking error", xlabel="t [s]", ylabel="error", marker=""),
        "part2_fig10_error.png"))  # fmt: skip
    fb = np.column_stack([-sweep.gain(t) @ x for t, x in zip(tr.t, tr.x.T)])
    ff = np.column_stack([sweep.feedforward(t) for t in tr.t])
    figures.append(out.savefig(plots.series_figure(
        tr.t, {"dT feedback": fb[0], "dT feedforward": ff[0],
               "tau feedback": fb[1], "tau feedforward": ff[1]},
        "Figure 11 - control = feedback + feedforward", xlabel="t [s]",
        ylabel="control", marker=""), "part2_fig11_decomposition.png"))  # fmt: skip
    R = np.diag(COST_PRESETS["balanced"].R)

    def cum(traj):  # the held control's energy, exact at every node
        power = np.einsum("it,ij,jt->t", traj.u, R, traj.u)
        return np.concatenate([[0.0], np.cumsum(np.diff(traj.t) * power[:-1])])

    figures.append(out.savefig(plots.series_figure(
        tr.t, {"optimal tracker": cum(tr), "reference plan": cum(ref)},
        "Figure 12 - cumulative control energy", xlabel="t [s]",
        ylabel="int u'Ru dt", marker=""), "part2_fig12_effort.png"))  # fmt: skip
    figures.append(out.savefig(plots.series_figure(
        OFFSET_SCALES,
        {"||e(tf)||": offset["terminal_error"], "J / 1000": np.array(offset["cost"]) / 1000},
        "Figure 13 - robustness to the initial offset", xlabel="offset scale",
        ylabel="value"), "part2_fig13_offset.png"))  # fmt: skip
    figures.append(out.savefig(plots.series_figure(
        NOISE_LEVELS,
        {"||e(tf)||": noise["terminal_error"], "J / 1000": np.array(noise["cost"]) / 1000},
        "Figure 14 - robustness to a corrupted reference plan", xlabel="noise sigma",
        ylabel="value"), "part2_fig14_noise.png"))  # fmt: skip
    figures.append(out.savefig(plots.series_figure(
        tr.t, {"reference plan (autonomous)": H_ref, "tracker (time-varying)": H_trk},
        "Figure 15 - Hamiltonian", xlabel="t [s]", ylabel="H", marker=""),
        "part2_fig15_hamiltonian.png"))  # fmt: skip
    return figures
