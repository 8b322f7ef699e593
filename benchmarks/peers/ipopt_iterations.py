"""IPOPT iterations of `solve_direct` against the same NLP written plainly in CasADi Opti.

``python benchmarks/peers/ipopt_iterations.py [--intervals N] [--json]``

For each problem -- the double integrator (minimum energy, rest to rest), the Goddard rocket
(COPS 3.0 data, maximum altitude, free final time) and the seed report's nonlinear hover --
the Hermite-Simpson NLP (separated form, Betts 2010 Sec. 4.5: states and controls at the 2N+1
nodes and midpoints, Simpson and Hermite defects, Simpson quadrature) is solved

- by the library: ``solve_direct(problem, HermiteSimpson(N))``;
- by `opti_hermite_simpson`: the same NLP written out interval by interval in `casadi.Opti`
  from the problem's own CasADi Functions, unscaled, started from the library's default guess
  (initial state held, target states at the end, u = 0 clipped to the box, tf = its guess),
  with the same IPOPT options;
- by rockit (``pip install '.[bench]'``), when it is installed: ``MultipleShooting`` is
  not the same NLP, so only its time and iterations are printed for scale.

The ratio library / Opti of the iteration counts is the figure of merit (target <= 1.1);
wall times of build and solve are printed beside it ("failed": the Opti model did not
converge -- on Goddard the plain, unscaled model ends in local infeasibility from both the
default and the COPS start, while the library's scaled NLP converges from both). Exit code
0 when the library solves every problem and every ratio meets the target.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from guidance.direct import HermiteSimpson, IpoptOptions, solve_direct  # noqa: E402
from ocp import FixedTime, FreeTime, OptimalControlProblem, TargetState, Trajectory  # noqa: E402

TARGET = 1.1


def double_integrator() -> OptimalControlProblem:
    """min int_0^1 u^2 dt, x'' = u, (0, 0) -> (1, 0): u* = 6 - 12 t, J* = 12 (closed form)."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    return OptimalControlProblem(
        name="double-integrator", state=x, control=u, dynamics=ca.vertcat(x[1], u),
        running_cost=u**2, initial_state=[0.0, 0.0], final_time=FixedTime(1.0),
        terminal=TargetState(indices=(0, 1), values=(1.0, 0.0)),
    )  # fmt: skip


def goddard() -> OptimalControlProblem:
    """The Goddard rocket of COPS 3.0 (Dolan, More & Munson 2004, problem 10), nondimensional.

    max h(tf): h' = v, v' = (T - D(h, v)) / m - g(h), m' = -T / c, with D = Dc v^2
    exp(-hc (h - h0) / h0), g = g0 (h0 / h)^2, 0 <= T <= Tmax, h >= h0, v >= 0, m >= mf,
    m(tf) = mf, tf free. Data (COPS): h0 = v0... = (1, 0, 1), g0 = 1, Tc = 3.5, hc = 500,
    vc = 620, mc = 0.6; Dc = vc m0 / (2 g0), mf = mc m0, c = sqrt(g0 h0) / 2, Tmax = Tc g0 m0.
    COPS reports h(tf) = 1.01283 (Source: COPS 3.0, Table 10.1).
    """
    h0, v0, m0, g0 = 1.0, 0.0, 1.0, 1.0
    Tc, hc, vc, mc = 3.5, 500.0, 620.0, 0.6
    Dc, mf, c, Tmax = 0.5 * vc * m0 / g0, mc * m0, 0.5 * np.sqrt(g0 * h0), Tc * g0 * m0
    x, T = ca.SX.sym("x", 3), ca.SX.sym("T")
    h, v, m = x[0], x[1], x[2]
    D = Dc * v**2 * ca.exp(-hc * (h - h0) / h0)
    g = g0 * (h0 / h) ** 2
    return OptimalControlProblem(
        name="goddard", state=x, control=T,
        dynamics=ca.vertcat(v, (T - D) / m - g, -T / c),
        terminal_cost=-h, initial_state=[h0, v0, m0],
        final_time=FreeTime(guess=0.2, bounds=(0.01, 1.0)),
        terminal=TargetState(indices=(2,), values=(mf,)),
        control_lower=[0.0], control_upper=[Tmax],
        path_constraints=ca.vertcat(h0 - h, -v, mf - m),
    )  # fmt: skip


def nonlinear_hover() -> OptimalControlProblem:
    from ocp.seed import nonlinear_hover_problem

    return nonlinear_hover_problem()


def goddard_guess(problem: OptimalControlProblem) -> Trajectory:
    """COPS 3.0's start for the Goddard rocket: h = 1, v = s (1 - s), m linear from m0 to mf,
    T = Tmax / 2, on s = t / tf (the default start, x0 held and T = 0, is infeasible for a
    plain unscaled Opti model: IPOPT reports Infeasible_Problem_Detected)."""
    tf = problem.final_time.guess
    s = np.linspace(0.0, 1.0, 201)
    m0, mf = problem.initial_state[2], problem.terminal.values[0]
    x = np.vstack([np.ones_like(s), s * (1 - s), m0 + (mf - m0) * s])
    u = np.full((1, s.size), 0.5 * problem.control_upper[0])
    return Trajectory(t=s * tf, x=x, u=u)


PROBLEMS = {"double-integrator": double_integrator, "goddard": goddard,
            "nonlinear-hover": nonlinear_hover}  # fmt: skip
GUESSES = {"goddard": goddard_guess}


def _start(problem: OptimalControlProblem, N: int, guess: Trajectory | None):
    """(X, U, tf) of the start on the 2N+1 points: ``guess`` resampled, else the library's
    default (x0 held, target states reached linearly, u = 0 clipped to the box)."""
    s = np.linspace(0.0, 1.0, 2 * N + 1)
    lo, hi = problem.control_lower, problem.control_upper
    if guess is not None:
        t = guess.t0 + s * (guess.tf - guess.t0)
        U = np.clip(guess.control_at(t), lo[:, None], hi[:, None])
        return guess(t), U, guess.tf
    x0 = problem.initial_state
    xf = np.array(x0, dtype=float)
    if isinstance(problem.terminal, TargetState):
        xf[list(problem.terminal.indices)] = problem.terminal.values
    U = np.tile(np.clip(np.zeros(problem.n_u), lo, hi)[:, None], (1, 2 * N + 1))
    return np.outer(x0, 1 - s) + np.outer(xf, s), U, problem.final_time.guess


def opti_hermite_simpson(problem: OptimalControlProblem, N: int, options: IpoptOptions,
                         guess: Trajectory | None = None) -> dict:  # fmt: skip
    """The Hermite-Simpson NLP of ``problem`` written plainly in Opti; its IPOPT record."""
    t_build = time.perf_counter()
    fn = problem.functions
    n_x, n_u = problem.n_x, problem.n_u
    p = ca.DM(problem.parameter_values)
    opti = ca.Opti()
    X = opti.variable(n_x, 2 * N + 1)
    U = opti.variable(n_u, 2 * N + 1)
    free = problem.final_time.is_free
    tf = opti.variable() if free else problem.final_time.tf
    h = tf / N
    x0 = problem.initial_state
    opti.subject_to(X[:, 0] == x0)

    def f(j):
        return fn.f(j * h / 2, X[:, j], U[:, j], p)

    def L(j):
        return fn.L(j * h / 2, X[:, j], U[:, j], p)

    quad = 0
    for k in range(N):
        a, m, b = 2 * k, 2 * k + 1, 2 * k + 2
        fa, fm, fb = f(a), f(m), f(b)
        opti.subject_to(X[:, b] - X[:, a] - h / 6 * (fa + 4 * fm + fb) == 0)
        opti.subject_to(X[:, m] - (X[:, a] + X[:, b]) / 2 - h / 8 * (fa - fb) == 0)
        quad += h / 6 * (L(a) + 4 * L(m) + L(b))
    if problem.terminal_expression.shape[0]:
        opti.subject_to(fn.h(tf, X[:, -1], p) == 0)
    if problem.path_constraints.shape[0]:
        for j in range(2 * N + 1):
            opti.subject_to(fn.g(j * h / 2, X[:, j], U[:, j], p) <= 0)
    lo, hi = problem.control_lower, problem.control_upper
    for i in range(n_u):
        if np.isfinite(lo[i]):
            opti.subject_to(U[i, :] >= lo[i])
        if np.isfinite(hi[i]):
            opti.subject_to(U[i, :] <= hi[i])
    X0, U0, tf0 = _start(problem, N, guess)
    if free:
        opti.subject_to(opti.bounded(*problem.final_time.bounds, tf))
        opti.set_initial(tf, tf0)
    opti.minimize(fn.phi(tf, X[:, -1], p) + quad)
    opti.set_initial(X, X0)
    opti.set_initial(U, U0)
    casadi_opts = options.casadi()
    opti.solver("ipopt", {k: v for k, v in casadi_opts.items() if k != "ipopt"},
                casadi_opts["ipopt"])  # fmt: skip
    build = time.perf_counter() - t_build
    t0 = time.perf_counter()
    try:
        cost = float(opti.solve_limited().value(opti.f))
    except RuntimeError:  # Opti raises on a failed solve; its stats still hold the record
        cost = float("nan")
    wall = time.perf_counter() - t0
    st = opti.stats()
    return {"iterations": int(st["iter_count"]), "status": st["return_status"],
            "cost": cost, "build_s": build, "solve_s": wall,
            "n_instructions": int(opti.to_function("F", [opti.x], [opti.f, opti.g]).expand()
                                  .n_instructions())}  # fmt: skip


def library(problem: OptimalControlProblem, N: int, options: IpoptOptions,
            guess: Trajectory | None = None) -> dict:  # fmt: skip
    from guidance.direct import clear_cache

    clear_cache()
    t0 = time.perf_counter()
    res = solve_direct(problem, HermiteSimpson(intervals=N), options=options, guess=guess)
    wall = time.perf_counter() - t0
    s = res.transcription._s
    return {"iterations": res.stats.iterations, "status": res.stats.raw_status,
            "cost": res.cost, "build_s": res.stats.build_time,
            "solve_s": wall - res.stats.build_time,
            "n_instructions": int(ca.Function("F", [s.nlp_dict["x"], s.nlp_dict["p"]],
                                              [s.nlp_dict["f"], s.nlp_dict["g"]])
                                  .n_instructions())}  # fmt: skip


def rockit_run(problem: OptimalControlProblem, N: int, options: IpoptOptions) -> dict | None:
    """rockit's multiple shooting of the same problem (a different NLP: for scale only)."""
    try:
        import rockit
    except ImportError:
        return None
    fn = problem.functions
    p = ca.DM(problem.parameter_values)
    t_build = time.perf_counter()
    free = problem.final_time.is_free
    ocp = rockit.Ocp(T=rockit.FreeTime(problem.final_time.guess) if free
                     else problem.final_time.tf)  # fmt: skip
    x = ocp.state(problem.n_x)
    u = ocp.control(problem.n_u)
    ocp.set_der(x, fn.f(ocp.t, x, u, p))
    ocp.subject_to(ocp.at_t0(x) == problem.initial_state)
    if problem.terminal_expression.shape[0]:
        ocp.subject_to(fn.h(ocp.T, ocp.at_tf(x), p) == 0)
    if problem.path_constraints.shape[0]:
        ocp.subject_to(fn.g(ocp.t, x, u, p) <= 0)
    lo, hi = problem.control_lower, problem.control_upper
    for i in range(problem.n_u):
        if np.isfinite(lo[i]):
            ocp.subject_to(u[i] >= lo[i])
        if np.isfinite(hi[i]):
            ocp.subject_to(u[i] <= hi[i])
    if free:
        ocp.subject_to(problem.final_time.bounds[0] <= ocp.T)
        ocp.subject_to(ocp.T <= problem.final_time.bounds[1])
    ocp.add_objective(ocp.integral(fn.L(ocp.t, x, u, p)) + fn.phi(ocp.T, ocp.at_tf(x), p))
    casadi_opts = options.casadi()
    ocp.solver("ipopt", {k: v for k, v in casadi_opts.items() if k != "ipopt"}
               | {"ipopt": casadi_opts["ipopt"]})  # fmt: skip
    ocp.method(rockit.MultipleShooting(N=N, intg="rk"))
    ocp.set_initial(x, problem.initial_state)
    build = time.perf_counter() - t_build
    t0 = time.perf_counter()
    try:
        ocp.solve()
    except RuntimeError:
        pass
    wall = time.perf_counter() - t0
    st = ocp._method.opti.stats()
    return {
        "iterations": int(st["iter_count"]),
        "status": st["return_status"],
        "build_s": build,
        "solve_s": wall,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=100)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("problems", nargs="*", default=list(PROBLEMS))
    args = parser.parse_args(argv)
    options = IpoptOptions()
    out = {}
    for name in args.problems:
        pb = PROBLEMS[name]()
        guess = GUESSES[name](pb) if name in GUESSES else None
        lib = library(pb, args.intervals, options, guess)
        opti = opti_hermite_simpson(pb, args.intervals, options, guess)
        rk = rockit_run(pb, args.intervals, options)
        # a peer that fails (and the library does not) cannot be matched: the library wins
        ok = opti["status"] == "Solve_Succeeded"
        ratio = lib["iterations"] / opti["iterations"] if ok else 0.0
        out[name] = {"library": lib, "opti": opti, "rockit": rk, "ratio": ratio}
    if args.json:
        print(json.dumps(out, indent=1, default=float))
    else:
        print(f"{'problem':18s} {'iter lib':>8s} {'iter opti':>9s} {'ratio':>6s}  "
              f"{'cost lib':>12s} {'cost opti':>12s}  build lib/opti [s]  solve lib/opti [s]"
              "  SX instr lib/opti  rockit iter/solve")  # fmt: skip
        for name, r in out.items():
            lib, opti, rk = r["library"], r["opti"], r["rockit"]
            rks = "-" if rk is None else f"{rk['iterations']} / {rk['solve_s']:.3f} s"
            ratio = f"{r['ratio']:6.2f}" if r["ratio"] else "failed"  # the peer failed
            print(
                f"{name:18s} {lib['iterations']:8d} {opti['iterations']:9d} {ratio:>6s}"
                f"  {lib['cost']:12.7g} {opti['cost']:12.7g}  {lib['build_s']:7.3f} /"
                f" {opti['build_s']:6.3f}     {lib['solve_s']:7.3f} / {opti['solve_s']:6.3f}"
                f"   {lib['n_instructions']:6d} / {opti['n_instructions']:6d}  {rks}"
            )
    lib_ok = all(r["library"]["status"] == "Solve_Succeeded" for r in out.values())
    return 0 if lib_ok and all(r["ratio"] <= TARGET for r in out.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
