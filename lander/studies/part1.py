"""Part I of the seed report: fixed-time LQR about the hover and descent trims.

Preset sweep, controllability of both trims at t = 0 and 15 s, finite-horizon Gramians,
sensitivity of each trim's law to the size of the initial error when flown on the nonlinear
plant, transients, and the sweep's validation residuals; each number beside the report's.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from indirect.reachability import controllability, minimum_energy, reachability_gramian
from indirect.riccati import riccati_sweep, simulate_closed_loop, solve_riccati
from lander import plots
from lander.studies import StudyResult, Table, failure, solved_trajectory
from lander.studies._quadrature import held_cost, held_integral, quadratic_form
from ocp.models import IX
from ocp.seed import (
    COST_PRESETS,
    NONLINEAR_HORIZON,
    REGULATION_X0,
    SEED_HORIZON,
    SEED_POINTS,
    nonlinear_hover_problem,
    regulation_problem,
    seed_lander,
    seed_plant,
)

PART = "part1"
TITLE = "Part I: fixed-time LQR around the hover and descent trims"

# Source: seed report, Section IV, controllability table (sigma_1, sigma_6, sigma_7).
REPORT_SIGMA = {
    "hover": (0.98, 0.0489, 0.0),
    "descent_t0": (0.98, 0.0489, 0.0),
    "hover_t15": (0.98, 0.0489, 0.0),
    "descent_t15": (0.98, 0.1, 0.0),
}
# Source: seed report, Section IV, "Validation" table.
REPORT_TERMINAL_RICCATI = 1.22e-14
REPORT_TERMINAL_ERROR = 4.51e-6
# Source: seed report, Section I parameter table: "g 9.81 m/s^2" (its tables used 9.8).
REPORT_PRINTED_GRAVITY = 9.81
SENSITIVITY_SCALES = (0.25, 0.5, 1.0, 2.0, 3.0, 4.0)


def _quad(problem, traj, W, of: str) -> float:
    """integral v^T W v dt (v the state or the control) of a held-control RK4 flight, as
    accurate as the flight (`_quadrature.held_integral`; the trapezoid on the samples is not:
    the control jumps at every node)."""
    return held_integral(problem, traj, quadratic_form(problem, W, of=of))


def _grid():
    return np.linspace(0.0, SEED_HORIZON, SEED_POINTS)


def preset_sweep(progress=lambda s: None) -> tuple[dict[str, dict], list[str]]:
    """Each preset on the hover plant (as published): state cost, control energy, ||x(tf)||.

    Returns ({preset: its numbers}, the solves that failed).
    """
    out: dict[str, dict] = {}
    failures: list[str] = []
    for name, cp in COST_PRESETS.items():
        progress(f"part1: preset {name}")
        problem = regulation_problem(trim="hover", preset=name)
        res = solve_riccati(problem, t_grid=_grid())
        failures += failure(f"preset {name} (Riccati)", res)
        tr = solved_trajectory(f"preset {name} (Riccati)", res)
        out[name] = {
            "state_cost": _quad(problem, tr, np.diag(cp.Q), "state"),
            "control_energy": _quad(problem, tr, np.diag(cp.R), "control"),
            "terminal_state_norm": float(np.linalg.norm(tr.x[:, -1])),
            "total_cost": None if res.cost is None else float(res.cost),
            "saturated": bool(res.saturated),
        }
    return out, failures


def controllability_table() -> dict:
    out = {}
    for key, trim, t in (
        ("hover", "hover", 0.0),
        ("descent_t0", "descent", 0.0),
        ("hover_t15", "hover", 15.0),
        ("descent_t15", "descent", 15.0),
    ):
        A, B, _ = seed_plant(trim, "published").at(t)
        rep = controllability(A, B)
        out[key] = {"rank": rep.rank, "singular_values": rep.singular_values.tolist()}
    return out


def gramian_study(horizons=(2.0, 5.0, 10.0, 15.0, 20.0)) -> dict:
    """Minimum energy to displace p_x by 1 m from rest, and lambda_min(W), against the horizon."""
    e_px = np.eye(7)[IX.px]
    out: dict[str, Any] = {"horizon": list(horizons)}
    for trim in ("hover", "descent"):
        plant = seed_plant(trim, "published")
        energies, lam_min = [], []
        for T in horizons:
            W = reachability_gramian(plant, 0.0, T)
            energies.append(minimum_energy(W, e_px))
            lam_min.append(float(np.linalg.eigvalsh(W)[0]))
        out[trim] = {"px_minimum_energy": energies, "lambda_min": lam_min}
    return out


def _trim_controller(trim: str, sweep):
    """The trim's LQ law in the nonlinear plant's hover-deviation coordinates.

    Hover: u = law(t, x). Descent: the law acts on the deviation from the descent trim
    x*(t) = (0, ..., m*(t) - m0), u*(t) = ((m*(t) - m0) g, 0).
    """
    if trim == "hover":
        return sweep.control
    lander = seed_lander()
    prm = lander.params
    m_star = ca.Function("m_star", [lander.time], [lander.descent_mass(lander.time)])

    def law(t, x):
        dm = float(m_star(t)) - prm.wet_mass
        x_star = np.zeros(7)
        x_star[IX.m] = dm
        return np.array([dm * prm.gravity, 0.0]) + sweep.control(t, x - x_star)

    return law


def sensitivity_study(progress=lambda s: None) -> dict:
    """Each trim's law flown on the nonlinear lander from alpha x0, against its own prediction.

    The ratio J_nonlinear / V_linear(0, alpha x0) is 1 when the linear model is exact; it is
    computed over the 4 s near-hover window of Part IV, because over the 20 s Part I horizon
    the true plant cannot hover at all (the hover burn alone spends 0.98 kg/s, 19.6 kg of
    the 20 kg vehicle). Both linearizations are shown: a law designed on the printed
    matrices (+g at (v_x, theta)) pushes the wrong way horizontally.
    """
    cp = COST_PRESETS["balanced"]
    grid = np.linspace(0.0, NONLINEAR_HORIZON, 81)
    out = {"scale": list(SENSITIVITY_SCALES), "horizon": NONLINEAR_HORIZON}
    for linearization in ("derived", "published"):
        for trim in ("hover", "descent"):
            progress(f"part1: sensitivity, {trim} law ({linearization}) on the nonlinear plant")
            lq = regulation_problem(trim=trim, linearization=linearization, tf=NONLINEAR_HORIZON)
            sweep = riccati_sweep(lq)
            law = _trim_controller(trim, sweep)
            ratio, terminal = [], []
            for a in SENSITIVITY_SCALES:
                x0 = a * REGULATION_X0
                plant = nonlinear_hover_problem(initial_state=x0, tf=NONLINEAR_HORIZON)
                tr, _ = simulate_closed_loop(plant, law, grid)
                J = _quad(plant, tr, np.diag(cp.Q), "state")
                J += _quad(plant, tr, np.diag(cp.R), "control")
                J += float(tr.x[:, -1] @ np.diag(cp.Qf) @ tr.x[:, -1])
                ratio.append(J / sweep.value(0.0, x0))
                terminal.append(float(np.linalg.norm(tr.x[:, -1])))
            out[f"{trim}_{linearization}"] = {"cost_ratio": ratio, "terminal_error": terminal}
    return out


def run(out=None, progress=lambda s: None) -> StudyResult:
    """Run Part I: presets, controllability, Gramians, sensitivity, validation.

    Parameters
    ----------
    out : OutputDir, optional
        Where the figures go (none drawn when None).
    progress : callable
        Called with one line per stage (for stderr).

    Returns
    -------
    StudyResult
        The data (``--json``), the three tables beside the report's numbers, the figures,
        and the solves that failed.
    """
    presets, failures = preset_sweep(progress)
    progress("part1: controllability and Gramians")
    ctrb = controllability_table()
    gram = gramian_study()
    sens = sensitivity_study(progress)
    hover = solve_riccati(regulation_problem(trim="hover"), t_grid=_grid())
    descent = solve_riccati(regulation_problem(trim="descent"), t_grid=_grid())
    cheap = solve_riccati(regulation_problem(trim="hover", preset="cheap_th"), t_grid=_grid())
    for what, res in (("hover (balanced)", hover), ("descent (balanced)", descent)):
        failures += failure(f"{what} Riccati", res)
    failures += failure("hover (cheap_th) Riccati", cheap)
    trajs = {
        "hover LTI": solved_trajectory("hover (balanced) Riccati", hover),
        "descent LTV": solved_trajectory("descent (balanced) Riccati", descent),
    }
    hover_flown = held_cost(regulation_problem(trim="hover"), trajs["hover LTI"])
    x_tf = solved_trajectory("hover (cheap_th) Riccati", cheap).x[:, -1]
    validation = {
        "riccati_terminal_residual": hover.stats.extra["terminal_residual"],
        "terminal_error_cheap_th": float(np.linalg.norm(x_tf)),
        "terminal_error_cheap_th_inf": float(np.abs(x_tf).max()),
        "value_function_vs_simulated_cost": [hover.predicted_cost, hover_flown],
    }
    data = {
        "controllability": ctrb,
        "presets": presets,
        "gramian": gram,
        "sensitivity": sens,
        "validation": validation,
    }
    tables = _tables(ctrb, presets, validation, hover.predicted_cost, hover_flown)
    figures = [] if out is None else _figures(out, presets, gram, sens, trajs)
    return StudyResult(PART, TITLE, data, tables, figures, failures=failures)


def _tables(ctrb, presets, validation, predicted: float, hover_flown: float) -> list[Table]:
    """Controllability, the preset sweep and the validation, beside the report's numbers."""
    return [
        Table(
            "Part I - controllability of [B, AB, ..., A^6 B] (report beside ours)",
            ["plant", "rank", "sigma_1", "report", "sigma_6", "report", "sigma_7", "report"],
            [
                [
                    k,
                    f"{v['rank']}/7",
                    v["singular_values"][0],
                    REPORT_SIGMA[k][0],
                    v["singular_values"][5],
                    REPORT_SIGMA[k][1],
                    v["singular_values"][6],
                    REPORT_SIGMA[k][2],
                ]
                for k, v in ctrb.items()
            ],  # fmt: skip
            [
                "singular values of the raw matrix C, not of the Gramian "
                "(docs/reference/seed-notes.md)",
                f"computed with g = {seed_lander().params.gravity:g}: the report's tables used "
                f"it, not the {REPORT_PRINTED_GRAVITY:g} it prints",
            ],
        ),
        Table(
            "Part I - cost presets on the hover plant (as published), tf = 20 s",
            ["preset", "state cost", "control energy", "||x(tf)||_2", "saturated"],
            [
                [k, v["state_cost"], v["control_energy"], v["terminal_state_norm"], v["saturated"]]
                for k, v in presets.items()
            ],  # fmt: skip
            ["the report gives these only as a figure (Figure 1)"],
        ),
        Table(
            "Part I - validation",
            ["metric", "ours", "report"],
            [
                [
                    "||S(tf) - Qf||_inf",
                    validation["riccati_terminal_residual"],
                    REPORT_TERMINAL_RICCATI,
                ],
                [
                    "||e(tf)||_2 (cheap_th)",
                    validation["terminal_error_cheap_th"],
                    REPORT_TERMINAL_ERROR,
                ],
                ["V(0, x0) vs simulated J (balanced)", predicted, hover_flown],
            ],  # fmt: skip
            [
                f"erratum: the report's ||e(tf)|| = {REPORT_TERMINAL_ERROR:.3g} is most likely "
                "the 2-norm of the cheap_th terminal state with a misprinted exponent "
                "(docs/reference/seed-notes.md): ours is "
                f"{validation['terminal_error_cheap_th']:.3g}",
                "S(tf) = Qf holds by construction (the sweep starts there): 0 is exact",
                "V(0, x0) is the continuous optimum; the simulated J uses RK4 with the control"
                f" held over each {SEED_HORIZON / (SEED_POINTS - 1):g} s step, so it differs at"
                " O(dt); J is integrated along the flight itself (held control exact, the state"
                " on each step's Hermite cubic), not by the trapezoid on the samples",
            ],
        ),
    ]


def _figures(out, presets, gram, sens, trajs) -> list:
    """Figures 1-6 of the report, redrawn from our solutions (written to ``out``)."""
    figures = []
    figures.append(out.savefig(plots.bars_figure(
        list(presets),
        {m: [v[m] for v in presets.values()]
         for m in ("state_cost", "control_energy", "terminal_state_norm")},
        "Figure 1 - cost preset sweep on the hover LTI plant",
    ), "part1_fig01_presets.png"))  # fmt: skip
    figures.append(out.savefig(plots.series_figure(
        gram["horizon"],
        {f"{trim}: min energy to move p_x 1 m": gram[trim]["px_minimum_energy"]
         for trim in ("hover", "descent")},
        "Figure 2 - Gramian: cost of horizontal authority vs horizon",
        xlabel="horizon T [s]", ylabel="x_f^T W^-1 x_f", logy=True,
    ), "part1_fig02_gramian.png"))  # fmt: skip
    figures.append(out.savefig(plots.series_figure(
        sens["scale"],
        {f"{k.replace('_', ' law, ')} linearization": v["cost_ratio"]
         for k, v in sens.items() if isinstance(v, dict)},
        "Figure 3 - sensitivity to initial error (nonlinear plant, 4 s)",
        xlabel="initial error scale alpha", ylabel="J_nonlinear / V_linear",
    ), "part1_fig03_sensitivity.png"))  # fmt: skip
    figures.append(out.savefig(
        plots.states_figure(trajs, "Figures 4-5 - states, hover vs descent (balanced)"),
        "part1_fig04_states.png",
    ))  # fmt: skip
    box = regulation_problem()
    figures.append(out.savefig(plots.controls_figure(
        trajs, "Figure 5 - controls", lower=box.control_lower, upper=box.control_upper,
    ), "part1_fig05_controls.png"))  # fmt: skip
    figures.append(out.savefig(
        plots.mission_plane(trajs, "Figure 6 - mission plane with attitude", ground=None),
        "part1_fig06_mission_plane.png",
    ))  # fmt: skip
    return figures
