"""Part III of the seed report: minimum-time ascent and the two-phase ascent -> landing mission.

Phase A (minimum-time ascent to 8 m for v_z,sky = -2, 0, +2 m/s) and the missions on the flat
(M1) and platform (M2) manifolds are solved by indirect single shooting (`solve_shooting`,
`solve_mission`), and every number is set beside the report's (seed report, Section VI,
with the data of seed-notes.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from indirect.mission import PhaseSetup, solve_mission
from indirect.pmp import PMPSystem
from indirect.shooting import solve_shooting
from indirect.shooting_methods import ShootingOptions
from lander.output import OutputDir
from lander.studies import StudyResult, Table, failure, solved_trajectory
from lander.studies._part3_common import (
    ASCENT_SINGULAR,
    REPORT_MISSION,
    REPORT_SENSITIVITY,
    _hamiltonian,
)
from lander.studies._part3_figures import make_figures
from lander.studies._quadrature import extremal_integral, quadratic_form
from ocp.models.planar import IU, IX
from ocp.problem import FixedTime
from ocp.seed import ascent_problem, mission_problem, seed_lander
from ocp.status import Status

PART = "part3"
TITLE = "Part III: minimum-time ascent and the ascent -> landing mission (indirect shooting)"

VZ_SKY = (-2.0, 0.0, 2.0)
# Source: seed report, Section VI, Phase A text: t1 = 2.39, 2.16, 1.98 s; switch at 59-71 %
# of t1; propellant ~2.08 kg; H_A ~ 0.
REPORT_T1 = {-2.0: 2.39, 0.0: 2.16, 2.0: 1.98}
REPORT_SWITCH_FRACTION = (0.59, 0.71)
REPORT_PROPELLANT = 2.08
# Source: seed report, Section VI, "Manifold Comparison" text: "2.4x more energy on M2".
REPORT_ENERGY_RATIO = 2.4
# Source: seed report, Section VI, "Manifold Comparison" table: M2 Phase B duration [s].
REPORT_PLATFORM_PHASE_B = 5.157
SENSITIVITY_STEP = 0.05
# Continuation in a fixed Phase B duration (our diagnostic): step and end [s].
BRANCH_STEP = 0.25
BRANCH_END = 8.0

# Solver settings of the study (our choices; the report gives only "12 random multi-starts").
ASCENT_STARTS = 12
LANDING_STARTS = 8
ASCENT_OPTIONS = ShootingOptions(homotopy=(0.01,), stall_iterations=10, integrator="cvodes")


def _ascent_setup() -> PhaseSetup:
    return PhaseSetup(
        options=ASCENT_OPTIONS, starts=ASCENT_STARTS, seed=0, singular_controls=ASCENT_SINGULAR
    )


def _landing_setup() -> PhaseSetup:
    return PhaseSetup(starts=LANDING_STARTS, seed=0)


def _propellant(problem, traj) -> float:
    """alpha * integral T dt with T = m0 g + dT [kg] (the published plant omits the hover burn
    in dm/dt, so the mass state alone does not give the propellant; seed-notes.md); the
    integral of dT on the extremal's own interpolant (`_quadrature.extremal_integral`)."""
    prm = seed_lander().params
    dT = np.zeros((problem.n_u, 1))
    dT[IU.dT] = 1.0
    pmp = PMPSystem(problem, singular_controls=ASCENT_SINGULAR)
    integral = extremal_integral(problem, traj, _linear_form(problem, dT), pmp=pmp)
    return float(prm.alpha * (prm.hover_thrust * (traj.t[-1] - traj.t[0]) + integral))


def _linear_form(problem, c):
    import casadi as ca

    args = [problem.time, problem.state, problem.control, problem.parameters]
    return ca.Function("linear_form", args, [ca.dot(ca.DM(c), problem.control)])


def _control_energy(problem, traj) -> float:
    """integral u^T R u dt on the extremal's own interpolant (not the trapezoid on samples)."""
    return extremal_integral(problem, traj, quadratic_form(problem, problem.quadratic_weights.R))


def _terminal_sensitivity(problem, result, step: float = SENSITIVITY_STEP) -> float:
    """Worst ||terminal residual||_inf when the handoff state is perturbed by +-step per
    component and the nominal (lam(0), nu, tf) of the phase are flown unchanged."""
    pmp = PMPSystem(problem)
    pv = problem.parameter_values
    lam0, nu, tf = result.initial_costate, result.nu, result.final_time
    worst = 0.0
    for i in range(problem.n_x):
        for sgn in (1.0, -1.0):
            x0 = problem.initial_state.copy()
            x0[i] += sgn * step
            sol = solve_ivp(
                lambda t, z: np.array(pmp.canonical(t, z, pv)).ravel(),
                (0.0, tf),
                np.concatenate([x0, lam0]),
                method="DOP853",
                rtol=1e-10,
                atol=1e-10,
            )
            z = sol.y[:, -1]
            res = pmp.terminal_residual(tf, z[: problem.n_x], z[problem.n_x :], nu)
            worst = max(worst, float(np.max(np.abs(res))))
    return worst


def _phase_b_summary(prob_b, res, t1: float) -> dict:
    tr = res.trajectory
    H = _hamiltonian(prob_b, res)
    return {
        "status": res.status.name,
        "phase_b_duration": res.final_time,
        "mission_time": t1 + res.final_time,
        "control_energy": _control_energy(prob_b, tr),
        "phase_b_cost": res.cost,
        "hamiltonian_tf": float(H[-1]),
        "min_altitude_phase_b": float(np.min(tr.x[IX.pz])),
        "touchdown": [float(tr.x[IX.px, -1]), float(tr.x[IX.pz, -1])],
        "residual_norm": res.residual_norm,
    }


def _duration_branch(
    prob_b, res, t1: float, step: float = BRANCH_STEP
) -> tuple[list[dict[str, Any]], list[tuple[Any, dict]], list[str]]:
    """Follow the fixed-duration extremals from the free-time one out to `BRANCH_END`.

    With the duration fixed at T the landing has an optimal cost J*(T), and dJ*/dT = H(T)
    (our costate convention); a free-time extremal is a zero of H(T). Continuation in T
    (each fixed-T shooting warm-started by the previous one) traces J*(T) and H(T), and
    every sign change of H beyond the starting point is refined into a further free-time
    extremal by free-time shooting from the bracketing fixed-T solution. Returns
    (branch points, further extremals, the sign changes whose refinement failed).
    """
    pmp = PMPSystem(prob_b)
    lam, nu = res.initial_costate, res.nu
    branch: list[dict[str, Any]] = []
    T = np.ceil(res.final_time / step) * step
    while T <= BRANCH_END + 1e-9:
        fixed = replace(prob_b, final_time=FixedTime(float(T)))
        r = solve_shooting(fixed, initial_costate=lam, nu=nu)
        if r.status not in (Status.SOLVED, Status.CONSTRAINT_VIOLATED):
            break
        tr = solved_trajectory(f"fixed-duration extremal T = {T:g} s", r, costate=True)
        lam_tr = tr.costate
        assert lam_tr is not None  # solved_trajectory(..., costate=True) checked it
        H_T = float(pmp.hamiltonian_along(tr.t[-1:], tr.x[:, -1:], lam_tr[:, -1:])[0])
        branch.append(
            {
                "duration": float(T),
                "cost": r.cost,
                "hamiltonian_T": H_T,
                "control_energy": _control_energy(fixed, tr),
                "min_altitude": float(np.min(tr.x[IX.pz])),
                "status": r.status.name,
                "_guess": (r.initial_costate, r.nu),
            }
        )
        lam, nu = r.initial_costate, r.nu
        T += step
    extra: list[tuple[Any, dict]] = []
    missed: list[str] = []
    for a, b in zip(branch, branch[1:]):
        if a["hamiltonian_T"] * b["hamiltonian_T"] < 0:
            # Linear interpolation of the zero of H(T) as the duration guess.
            Ta, Tb, Ha, Hb = a["duration"], b["duration"], a["hamiltonian_T"], b["hamiltonian_T"]
            guess = Ta - Ha * (Tb - Ta) / (Hb - Ha)
            lam_a, nu_a = a["_guess"]
            r = solve_shooting(prob_b, initial_costate=lam_a, nu=nu_a, tf=guess)
            if r.trajectory is not None and r.status.success:
                summary = _phase_b_summary(prob_b, r, t1)
                summary["terminal_sensitivity"] = _terminal_sensitivity(prob_b, r)
                extra.append((r, summary))
            else:
                missed += failure(f"free-time extremal between T = {Ta:g} and {Tb:g} s", r)
    for pt in branch:
        pt.pop("_guess")
    return branch, extra, missed


def run(out: OutputDir | None = None, progress: Callable[[str], None] = lambda s: None):
    """Run the Part III study: minimum-time ascents, then the two missions.

    Parameters
    ----------
    out : OutputDir, optional
        Where the figures go (none drawn when None).
    progress : callable
        Called with one line per stage (for stderr).

    Returns
    -------
    StudyResult
        The data (``--json``: ``ascent``, ``landing``), the two tables beside the report's
        numbers, the figures, and the solves that failed.
    """
    ascent_rows, ascent_data, ascent_results, failures = _ascents(progress)
    landing, missions, branches, mission_failures = _missions(progress)
    failures += mission_failures
    tables = [
        _ascent_table(ascent_rows, ascent_data),
        _mission_table(landing, missions, branches),
    ]
    figures = []
    if out is not None:
        figures = make_figures(out, ascent_results, missions, branches, landing)
    data = {"ascent": ascent_data, "landing": landing}
    return StudyResult(
        part=PART, title=TITLE, data=data, tables=tables, figures=figures, failures=failures
    )


def _ascents(progress):
    """Phase A for each v_z,sky: (table rows, JSON entries, {vz: (problem, result)}, failures)."""
    ascent_rows: list[list] = []
    ascent_data: list[dict[str, Any]] = []
    ascent_results: dict[float, tuple] = {}
    failures: list[str] = []
    for vz in VZ_SKY:
        progress(f"Phase A: minimum-time ascent, v_z,sky = {vz:+g} m/s")
        prob = ascent_problem(vz)
        a = _ascent_setup()
        res = solve_shooting(prob, options=a.options, starts=a.starts, seed=a.seed,
                             singular_controls=a.singular_controls)  # fmt: skip
        failures += failure(f"Phase A ascent, v_z,sky = {vz:+g} m/s", res)
        tr = res.trajectory
        if tr is None:  # counted in failures; nothing to measure or draw
            ascent_data.append({"vz_sky": vz, "status": res.status.name})
            continue
        ascent_results[vz] = (prob, res)
        entry = _ascent_entry(vz, prob, res, tr)
        ascent_data.append(entry)
        t_sw = entry["switch_time"]
        ascent_rows.append(
            [
                f"{vz:+g}",
                REPORT_T1[vz],
                entry["t1"],
                "{:.0f}-{:.0f} %".format(*(100 * np.array(REPORT_SWITCH_FRACTION))),
                None if t_sw is None else f"{100 * entry['switch_fraction']:.1f} %",
                REPORT_PROPELLANT,
                entry["propellant"],
                entry["hamiltonian_max_abs"],
                f"{res.starts_converged}/{res.starts_tried}",
            ]
        )
    return ascent_rows, ascent_data, ascent_results, failures


def _ascent_entry(vz: float, prob, res, tr) -> dict[str, Any]:
    """One ascent's JSON record: t1, the thrust switch, propellant, H, the starts."""
    thrust_switches = [ts for ts, ch in res.switch_times if ch == IU.dT]
    t_sw = thrust_switches[0] if thrust_switches else None
    H = _hamiltonian(prob, res, ASCENT_SINGULAR)
    return {
        "vz_sky": vz,
        "status": res.status.name,
        "t1": res.final_time,
        "switch_time": t_sw,
        "switch_fraction": None if t_sw is None else t_sw / res.final_time,
        "thrust_switches": len(thrust_switches),
        "propellant": _propellant(prob, tr),
        "hamiltonian_max_abs": float(np.max(np.abs(H))),
        "residual_norm": res.residual_norm,
        "starts_converged": res.starts_converged,
        "starts_tried": res.starts_tried,
        "singular_channels": [prob.control_names[c] for c in res.singular_channels],
        "mass_deviation_t1": float(tr.x[IX.m, -1]),
    }


def _missions(progress):
    """Each mission (ascent, then free-time landing) with its duration branch: (JSON entries by
    manifold, {manifold: (problem, result)}, {manifold: (branch, entry, extra)}, failures)."""
    landing: dict[str, dict[str, Any]] = {}
    missions: dict[str, tuple] = {}
    branches: dict[str, tuple] = {}
    failures: list[str] = []
    for manifold in ("flat", "platform"):
        progress(f"Mission on manifold {manifold}: ascent, then free-time landing")
        mp = mission_problem(manifold)
        res = solve_mission(mp, phases=[_ascent_setup(), _landing_setup()])
        missions[manifold] = (mp, res)
        failures += failure(f"mission on manifold {manifold}", res)
        entry: dict[str, Any] = {"status": res.status.name, "message": res.message}
        if len(res.phases) == 2 and res.phases[1].trajectory is not None:
            ph_a, ph_b = res.phases
            prob_b = mp.phases[1].with_initial_state(ph_a.trajectory.x[:, -1])
            entry.update(_mission_entry(prob_b, res, ph_a, ph_b))
            progress(f"  following the fixed-duration extremals of manifold {manifold}")
            branch, extra, missed = _duration_branch(prob_b, ph_b, ph_a.final_time)
            failures += [f"{manifold}: {m}" for m in missed]
            entry["duration_branch"] = branch
            entry["other_free_time_extremals"] = [summary for _, summary in extra]
            branches[manifold] = (branch, entry, extra)
        landing[manifold] = entry
    return landing, missions, branches, failures


def _mission_entry(prob_b, res, ph_a, ph_b) -> dict[str, Any]:
    """One mission's JSON record: times, Phase B's energy, H, altitude, touchdown, starts."""
    tr_b = ph_b.trajectory
    H_b = _hamiltonian(prob_b, ph_b)
    return {
        "mission_time": ph_a.final_time + ph_b.final_time,
        "ascent_time": ph_a.final_time,
        "phase_b_duration": ph_b.final_time,
        "control_energy": _control_energy(prob_b, tr_b),
        "phase_b_cost": ph_b.cost,
        "hamiltonian_tf": float(H_b[-1]),
        "hamiltonian_b_max_abs": float(np.max(np.abs(H_b))),
        "min_altitude": float(np.min(res.trajectory.x[IX.pz])),
        "min_altitude_phase_b": float(np.min(tr_b.x[IX.pz])),
        "touchdown": [float(tr_b.x[IX.px, -1]), float(tr_b.x[IX.pz, -1])],
        "residual_norm": ph_b.residual_norm,
        "nu": ph_b.nu.tolist(),
        "starts_converged": ph_b.starts_converged,
        "starts_tried": ph_b.starts_tried,
        "extremals": sorted(
            {
                (round(s.final_time, 4), round(s.cost, 3), bool(s.feasible))
                for s in ph_b.starts
                if s.status.success
            }
        ),
        "terminal_sensitivity": _terminal_sensitivity(prob_b, ph_b),
    }


def _ascent_table(ascent_rows, ascent_data) -> Table:
    """Table III-A: each ascent beside the report's t1, switch and propellant."""
    return Table(
        "Part III-A: minimum-time ascent (report beside ours)",
        [
            "v_z,sky",
            "t1 report [s]",
            "t1 ours [s]",
            "switch report",
            "switch ours",
            "propellant report [kg]",
            "propellant ours [kg]",
            "max |H_A|",
            "starts converged",
        ],
        ascent_rows,
        notes=[
            "torque held at 0 and reported singular (S_tau = lam_omega / I vanishes "
            "identically on the minimum-norm extremal)",
            "propellant = alpha * integral (m0 g + dT) dt on the extremal's own "
            "interpolant; the mass state of the published plant omits the hover burn "
            "(docs/reference/seed-notes.md), hence its deviation "
            + ", ".join(f"{e['mass_deviation_t1']:+.3g}" for e in ascent_data if "t1" in e)
            + " kg at t1",
        ],
    )


def _mission_table(landing, missions, branches) -> Table:
    """Table III-B: each mission (and each further free-time extremal) beside the report."""
    rows_b = []
    for manifold, entry in landing.items():
        rep = REPORT_MISSION[manifold]
        rows_b.append(
            [
                manifold,
                rep["mission_time"],
                entry.get("mission_time"),
                rep["control_energy"],
                entry.get("control_energy"),
                entry.get("hamiltonian_tf"),
                entry.get("min_altitude"),
                str(rep["touchdown"]),
                str(tuple(round(v, 4) for v in entry.get("touchdown", ()))),
                REPORT_SENSITIVITY[manifold],
                entry.get("terminal_sensitivity"),
                entry["status"],
            ]
        )
    for manifold, (_b, _entry, extra) in branches.items():
        rep = REPORT_MISSION[manifold]
        for _, summ in extra:
            rows_b.append(
                [
                    f"{manifold} (further extremal)",
                    rep["mission_time"],
                    summ["mission_time"],
                    rep["control_energy"],
                    summ["control_energy"],
                    summ["hamiltonian_tf"],
                    min(0.0, summ["min_altitude_phase_b"]),
                    str(rep["touchdown"]),
                    str(tuple(round(v, 4) for v in summ["touchdown"])),
                    REPORT_SENSITIVITY[manifold],
                    summ["terminal_sensitivity"],
                    summ["status"],
                ]
            )
    notes_b = _mission_notes(missions, landing, branches)
    return Table(
        "Part III-B: missions on M1 (flat) and M2 (platform), report beside ours",
        [
            "manifold",
            "t_f report [s]",
            "t_f ours [s]",
            "energy report",
            "energy ours",
            "H_B(t_f)",
            "min p_z [m]",
            "touchdown report",
            "touchdown ours",
            "sensitivity report",
            "sensitivity ours",
            "status",
        ],
        rows_b,
        notes=notes_b,
    )


def _mission_notes(missions, landing, branches) -> list[str]:
    """The footnotes of the mission table, every number in them computed by this run (or a
    report value from the constants above)."""
    notes = []
    Q = {m: np.diag(mp.phases[1].quadratic_weights.Q) for m, (mp, _res) in missions.items()}
    if {"flat", "platform"} <= set(Q):
        changed = np.nonzero(Q["flat"] != Q["platform"])[0]
        names = missions["platform"][0].phases[1].state_names
        notes.append(
            "erratum (docs/reference/seed-notes.md): the report's "
            f"'{REPORT_ENERGY_RATIO:g}x more energy on M2' "
            "compares Phase B runs with two different Q matrices (M2 replaces "
            + ", ".join(f"Q_{names[i]} = {Q['flat'][i]:g} by {Q['platform'][i]:g}" for i in changed)
            + ")"
        )
    notes.append(
        "several extremals satisfy the conditions; we return the cheapest converged one whose "
        "trajectory stays above ground (min p_z >= 0); all converged ones are listed in --json "
        "under 'extremals' as (duration, cost, above ground)"
    )
    sens = {m: e["terminal_sensitivity"] for m, e in landing.items() if "terminal_sensitivity" in e}
    text = (
        f"terminal sensitivity: worst ||terminal residual||_inf with the handoff state perturbed "
        f"by +-{SENSITIVITY_STEP} per component and the nominal lam(0), nu, tf flown unchanged; "
        "the report does not define its residual (its solver used the ratio trick instead of "
        "nu), so only the ratios compare: the report's M2 extremal is "
        f"{REPORT_SENSITIVITY['platform'] / REPORT_SENSITIVITY['flat']:.2g}x as sensitive as M1"
    )
    further = landing.get("platform", {}).get("other_free_time_extremals", [])
    if {"flat", "platform"} <= set(sens):
        text += f", our cheapest M2 extremal {sens['platform'] / sens['flat']:.2g}x"
        if further:
            worst = max(e["terminal_sensitivity"] for e in further)
            text += f" and our further M2 extremal {worst / sens['flat']:.2g}x"
    notes.append(text)
    flat = landing.get("flat", {})
    longer = [p for p in branches.get("flat", ([], None, None))[0]]
    if "phase_b_duration" in flat and longer:
        below = [p for p in longer if p["min_altitude"] < 0]
        falling = all(b["cost"] < a["cost"] for a, b in zip(longer, longer[1:]))
        notes.append(
            f"M1: the free-time extremal's Phase B lasts {flat['phase_b_duration']:.4g} s; "
            f"{len(below)} of the {len(longer)} longer fixed-duration extremals sampled "
            f"({longer[0]['duration']:g}-{longer[-1]['duration']:g} s) dip below ground (min "
            f"p_z down to {min(p['min_altitude'] for p in longer):.3g} m), while J*(T) "
            + ("keeps falling" if falling else "does not fall monotonically")
            + f" ({longer[0]['cost']:.6g} -> {longer[-1]['cost']:.6g}) and H(T) = dJ*/dT stays "
            + ("negative" if all(p["hamiltonian_T"] < 0 for p in longer) else "of both signs")
            + ": the reported M1 extremal sits at the onset of ground contact. The optimum "
            "with p_z >= 0 enforced as a state constraint is not an extremal of this "
            "unconstrained-PMP formulation"
        )
    plat = landing.get("platform", {})
    rep_tf = REPORT_MISSION["platform"]["mission_time"]
    match = [e for e in further if abs(e["mission_time"] - rep_tf) <= 0.01]
    if "mission_time" in plat and abs(plat["mission_time"] - rep_tf) > 0.01 and match:
        e = match[0]
        notes.append(
            f"erratum: on M2 the report's extremal (t_f {rep_tf:g} s, Phase B "
            f"{REPORT_PLATFORM_PHASE_B:g} s; ours t_f {e['mission_time']:.4g} s, Phase B "
            f"{e['phase_b_duration']:.4g} s) is a free-time extremal but not a minimum: its "
            f"Phase B cost {e['phase_b_cost']:.6g} exceeds the cheapest one's "
            f"{plat['phase_b_cost']:.6g} (our first platform row), J*(T) rising to a maximum "
            "there (dJ*/dT = H(T) changes sign from + to -); it is listed as the 'further "
            "extremal' row and in --json under landing.platform.other_free_time_extremals"
        )
    return notes
