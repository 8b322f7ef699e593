"""Integration of the canonical system arc by arc, with switching times as integration events.

Shared machinery of single and multiple shooting (private). On each arc the switched
(bang-bang) channels are held at a constant bound ``v``; every other channel follows its
closed-form minimiser ``u*(t, x, lam)`` of `PMPSystem`. An arc ends when a switching function
``S_i = dH/du_i`` crosses zero (a terminal `solve_ivp` event with a direction, never a sign
test inside the right-hand side), and the next arc starts from the event state with channel
``i`` moved to the other bound.

Sensitivities ``Phi = dz(t)/dw`` (w the shooting unknowns) follow the variational equations
``dPhi/dt = (dF/dz) Phi`` of the canonical field ``F`` (Jacobian by CasADi AD). At a switching
time ``t_s`` defined by ``S(t_s, z(t_s)) = 0`` the field jumps from ``F-`` to ``F+`` and the
sensitivity jumps by

    Phi+ = Phi- + (F+ - F-) (S_z Phi-) / S_dot,      S_dot = S_z F- + S_t,

which follows from ``delta z(t_s+) = delta z(t_s-) + (F- - F+) delta t_s`` and
``delta t_s = -S_z delta z / S_dot`` (implicit function theorem on the event condition).

References
----------
J. Stoer, R. Bulirsch, *Introduction to Numerical Analysis*, 3rd ed., Springer 2002, 7.3
(shooting, sensitivities). H. J. Oberle, W. Grimm, "BNDSCO", DLR report 515-89/22, 1989
(switching functions and jump conditions in multiple shooting).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from indirect.pmp import PMPSystem
from ocp.evaluation import NumericFunction


class PropagationError(RuntimeError):
    """The canonical system could not be integrated (blow-up, chattering, integrator failure)."""


@dataclass
class Arc:
    """One arc: times, states z = [x; lam] (2n, N) and the held bang-bang values ``v``;
    ``sol`` is solve_ivp's dense output over the arc (its rows beyond 2n are sensitivities
    and the cost), None for an empty span."""

    t: np.ndarray
    z: np.ndarray
    v: np.ndarray
    sol: Any = None


@dataclass
class Propagation:
    """Result of propagating ``z`` from ``t0`` to ``t1``."""

    z_end: np.ndarray
    phi_end: np.ndarray | None
    v_end: np.ndarray
    switch_times: list[tuple[float, int]] = field(default_factory=list)
    arcs: list[Arc] = field(default_factory=list)
    cost: float = 0.0


class CanonicalArcs:
    """The canonical field with the switched channels held, its Jacobian and the events.

    Parameters
    ----------
    pmp : PMPSystem
    """

    def __init__(self, pmp: PMPSystem) -> None:
        self.pmp = pmp
        prob = pmp.problem
        n = prob.n_x
        self.n = n
        affine = pmp.structure.affine_channels
        held = set(pmp.singular_controls)
        switched: tuple[int, ...] = ()
        if not (pmp.smoothing > 0 or "supplied" in pmp.structure.kinds):
            switched = tuple(ch for ch in affine if ch not in held)
        self.switched = switched
        self.rows = [affine.index(ch) for ch in switched]
        self.lo = prob.control_lower[list(switched)] if switched else np.zeros(0)
        self.hi = prob.control_upper[list(switched)] if switched else np.zeros(0)
        self.p = prob.parameter_values

        sym = ca.SX
        t = sym.sym("t")
        z = sym.sym("z", 2 * n)
        p = sym.sym("p", prob.n_p)
        v = sym.sym("v", len(switched))
        x, lam = z[:n], z[n:]
        u_star = pmp.control(t, x, lam, p)
        parts = []
        for i in range(prob.n_u):
            parts.append(v[switched.index(i)] if i in switched else u_star[i])
        u_arc = ca.vertcat(*parts) if parts else sym(0, 1)
        f = prob.functions.f(t, x, u_arc, p)
        Hx = pmp.Hx(t, x, u_arc, lam, p)
        F = ca.vertcat(f, -Hx)
        self._sym = (t, z, p, v, F)
        self._L = prob.functions.L(t, x, u_arc, p)
        self.field = NumericFunction(ca.Function("F_arc", [t, z, p, v], [F]))
        self.control = NumericFunction(ca.Function("u_arc", [t, z, p, v], [u_arc]))
        self.hamiltonian = NumericFunction(
            ca.Function("H_arc", [t, z, p, v], [pmp.H(t, x, u_arc, lam, p)])
        )
        S_all = pmp.switching(t, x, lam, p)
        S = ca.vertcat(*[S_all[r] for r in self.rows]) if self.rows else sym(0, 1)
        self.switching = NumericFunction(ca.Function("S_sw", [t, z, p], [S]))
        self.switching_jac = NumericFunction(
            ca.Function("S_sw_jac", [t, z, p], [ca.jacobian(S, z), ca.jacobian(S, t)])
        )
        # the right-hand sides by (m, with_cost), and the CVODES integrators by their options
        self._rhs: dict[tuple, NumericFunction] = {}
        self._cvodes_cache: dict[tuple, ca.Function] = {}

    # ------------------------------------------------------------------------------------
    def rhs(self, m: int, with_cost: bool) -> NumericFunction:
        """``y = [z; vec(Phi) (2n*m); q]`` -> dy/dt, built once per (m, with_cost)."""
        key = (m, with_cost)
        if key not in self._rhs:
            t, z, p, v, F = self._sym
            n2 = 2 * self.n
            parts = [F]
            ins = [z]
            if m:
                Phi = ca.SX.sym("Phi", n2, m)
                parts.append(ca.vec(ca.mtimes(ca.jacobian(F, z), Phi)))
                ins.append(ca.vec(Phi))
            if with_cost:
                parts.append(self._L)
                ins.append(ca.SX.sym("q"))
            y = ca.vertcat(*ins)
            self._rhs[key] = NumericFunction(ca.Function("rhs", [t, y, p, v], [ca.vertcat(*parts)]))
        return self._rhs[key]

    def initial_values(self, t0: float, z0: np.ndarray) -> np.ndarray:
        """Bang-bang values at the start of an arc: hi where S < 0, lo where S > 0."""
        if not self.switched:
            return np.zeros(0)
        S = self.switching.column(t0, z0, self.p)
        v = np.where(S < 0, self.hi, self.lo)
        band = self._band(z0)
        v = np.where(np.abs(S) <= band, 0.5 * (self.lo + self.hi), v)
        return v

    def _band(self, z) -> float:
        # |S| below this at the start of an arc counts as zero (a singular start): the channel
        # is held at mid-range until S leaves the band. Relative to the costate size.
        return 1e-12 * (1.0 + float(np.max(np.abs(z[self.n :]))))

    # ------------------------------------------------------------------------------------
    def propagate(
        self,
        t0: float,
        z0: np.ndarray,
        t1: float,
        *,
        seed: np.ndarray | None = None,
        dense: np.ndarray | None = None,
        with_cost: bool = False,
        method: str = "DOP853",
        rtol: float = 1e-10,
        atol: float = 1e-10,
        max_switches: int = 50,
        deadline=None,
    ) -> Propagation:
        """Integrate from ``(t0, z0)`` to ``t1``.

        Parameters
        ----------
        seed : ndarray (2n, m), optional
            ``Phi(t0)``: the sensitivities are propagated for these m columns.
        dense : ndarray, optional
            Times at which to sample the arcs (their ends are always included).
        with_cost : bool
            Integrate the running cost as a quadrature.
        deadline : ocp.Deadline, optional
            Checked in every right-hand-side evaluation: `ocp.TimeLimitReached` ends the
            integration from inside ``solve_ivp`` (a stiff or blowing-up arc can otherwise
            spend unbounded time in one call). CVODES runs are not interrupted (they are
            bounded by their step limit).
        """
        n2 = 2 * self.n
        m = 0 if seed is None else seed.shape[1]
        rhs = self.rhs(m, with_cost)
        v = self.initial_values(t0, z0)
        y = np.concatenate(
            [z0, np.zeros(0) if seed is None else seed.ravel(order="F"), [0.0] * with_cost]
        )
        out = Propagation(z_end=z0, phi_end=seed, v_end=v)
        if method == "cvodes" and not self.switched and dense is None:
            # No switching events on a smooth (or smoothed) law: the whole propagation, with
            # its variational equations, runs inside CasADi's compiled CVODES in one call.
            y = self._cvodes(t0, y, t1, m, with_cost, rtol, atol)
            return self._finish(out, y, v, m, with_cost)
        if method == "cvodes":
            method = "DOP853"
        t = t0
        band_mode = np.abs(self.switching.column(t0, z0, self.p)) <= self._band(z0)
        while True:
            fun = _wrap(rhs, self.p, v)
            if deadline is not None:
                deadline.check()
                fun = _timed(fun, deadline)
            events = self._events(v, band_mode, z0)
            sol, t_end, y_end, hit = _integrate(fun, t, t1, y, method, rtol, atol, events, dense)
            if dense is not None:
                inside = dense[(dense > t) & (dense < t_end)]
                ts = np.concatenate([[t], inside, [t_end]])
                zs = sol.sol(ts)[:n2] if sol is not None else np.repeat(y[:n2, None], 2, axis=1)
                zs[:, 0], zs[:, -1] = y[:n2], y_end[:n2]
                out.arcs.append(Arc(t=ts, z=zs, v=v.copy(), sol=getattr(sol, "sol", None)))
            t, y = t_end, np.array(y_end, dtype=float)
            if hit is None:
                break
            if len(out.switch_times) >= max_switches:
                raise PropagationError(f"more than {max_switches} switches (chattering?)")
            v_new, band_mode = self._switched_values(t, y[:n2], v, band_mode, hit)
            if m:
                y[n2 : n2 + n2 * m] = self._jump(t, y[:n2], v, v_new, hit, y[n2 : n2 + n2 * m], m)
            out.switch_times.append((t, self.switched[hit]))
            v = v_new
        return self._finish(out, y, v, m, with_cost)

    def _switched_values(self, t, z, v, band_mode, k):
        """The held values after channel ``k``'s switching event at ``(t, z)``, and the band
        modes: leaving a singular band the sign of S decides, else the bound flips."""
        v_new = v.copy()
        if band_mode[k]:
            S = float(self.switching.column(t, z, self.p)[k])
            v_new[k] = self.hi[k] if S < 0 else self.lo[k]
            band_mode = band_mode.copy()
            band_mode[k] = False
        else:
            v_new[k] = self.lo[k] if v[k] == self.hi[k] else self.hi[k]
        return v_new, band_mode

    def _finish(self, out: Propagation, y, v, m: int, with_cost: bool) -> Propagation:
        n2 = 2 * self.n
        out.z_end = y[:n2]
        out.v_end = v
        if m:
            out.phi_end = y[n2 : n2 + n2 * m].reshape((n2, m), order="F")
        if with_cost:
            out.cost = float(y[-1])
        return out

    def _cvodes(self, t0, y0, t1, m, with_cost, rtol, atol) -> np.ndarray:
        key = ("cvodes", m, with_cost, rtol, atol)
        if key not in self._cvodes_cache:
            rhs = self.rhs(m, with_cost).fun
            y = ca.SX.sym("y", rhs.size1_in(1))
            tau, ta, tb = ca.SX.sym("tau"), ca.SX.sym("ta"), ca.SX.sym("tb")
            p = ca.SX.sym("p", rhs.size1_in(2))
            # Time scaled to tau in [0, 1]: t = ta + (tb - ta) tau, one integrator for any span.
            ode = ca.densify((tb - ta) * rhs(ta + (tb - ta) * tau, y, p, ca.SX(0, 1)))
            dae = {"x": y, "t": tau, "p": ca.vertcat(ta, tb, p), "ode": ode}
            opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000}
            self._cvodes_cache[key] = ca.integrator("arc", "cvodes", dae, 0.0, 1.0, opts)
        try:
            res = self._cvodes_cache[key](x0=y0, p=np.concatenate([[t0, t1], self.p]))
        except RuntimeError as err:
            raise PropagationError(f"CVODES failed: {err}") from None
        y_end = np.array(res["xf"]).ravel()
        if not np.all(np.isfinite(y_end)):
            raise PropagationError("CVODES produced non-finite values")
        return y_end

    def _jump(self, t, z, v_old, v_new, k, phi_flat, m) -> np.ndarray:
        n2 = 2 * self.n
        Phi = phi_flat.reshape((n2, m), order="F")
        F_minus = self.field.column(t, z, self.p, v_old)
        F_plus = self.field.column(t, z, self.p, v_new)
        Sz, St = self.switching_jac(t, z, self.p)
        Sz = np.atleast_2d(Sz)[k]
        S_dot = float(Sz @ F_minus + float(np.ravel(St)[k]))
        if abs(S_dot) < 1e-14 * (1.0 + np.abs(Sz).max() * np.abs(F_minus).max()):
            raise PropagationError("tangential switching (dS/dt = 0): sensitivity undefined")
        Phi = Phi + np.outer(F_plus - F_minus, Sz @ Phi) / S_dot
        return Phi.ravel(order="F")

    def _events(self, v, band_mode, z0):
        events = []
        band = self._band(z0)
        for k in range(len(self.switched)):

            def ev(t, y, k=k):
                return float((self.switching.column(t, y[: 2 * self.n], self.p))[k])

            if band_mode[k]:

                def ev_band(t, y, k=k):
                    return ev(t, y, k) ** 2 - band**2

                ev_band.terminal, ev_band.direction = True, 1.0
                events.append(ev_band)
                continue
            ev.terminal = True
            # Holding hi means S < 0: the arc ends when S crosses zero upward, and vice versa.
            ev.direction = 1.0 if v[k] == self.hi[k] else -1.0
            events.append(ev)
        return events


def _integrate(fun, t, t1, y, method, rtol, atol, events, dense):
    """One arc by `solve_ivp` from ``(t, y)`` toward ``t1``, stopped by the first event:
    ``(sol, t_end, y_end, k)`` with k the event's index (None: ``t1`` reached; ``sol`` None
    for an empty span)."""
    if not t1 - t > 0:
        return None, t, y, None
    try:
        sol = solve_ivp(fun, (t, t1), y, method=method, rtol=rtol, atol=atol,
                        events=events or None, dense_output=dense is not None)  # fmt: skip
    except (ValueError, FloatingPointError, OverflowError) as err:
        raise PropagationError(f"integration failed at t = {t:.6g}: {err}") from None
    if sol.status == -1 or not np.all(np.isfinite(sol.y[:, -1])):
        raise PropagationError(f"integration failed at t = {sol.t[-1]:.6g}: {sol.message}")
    if sol.status == 1:
        for k, te in enumerate(sol.t_events):
            if len(te):
                return sol, float(te[0]), sol.y_events[k][0], k
    return sol, float(sol.t[-1]), sol.y[:, -1], None


def _wrap(rhs: NumericFunction, p, v):
    return rhs.bind(np.asarray(p, float), np.asarray(v, float))


def _timed(fun, deadline):
    check = deadline.check

    def timed(t, y):
        check()
        return fun(t, y)

    return timed
