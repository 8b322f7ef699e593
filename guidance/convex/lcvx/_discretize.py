"""Exact ZOH / FOH discretization of the scaled log-mass dynamics, symbolic in tf (CasADi).

Scaled variables (never public): ``r~ = r / L``, ``v~ = v / V``, ``z~ = ln m - ln m_wet``,
``u~ = u / A``, ``sigma~ = sigma / A``, time ``tau = t / T`` with ``T = L / V``, ``A = V / T``.
The continuous plant ``(A, B, c)`` is the AD Jacobian of `PointMassLander.log_mass_dynamics`
mapped through these scales. With gravity as a constant fifth input, the discrete map over one
step ``h = tf / (N T)`` is read off the exponential of the augmented matrix (Van Loan)::

    expm([[A, B_ext, 0], [0, 0, I], [0, 0, 0]] h) = [[Phi, P, Q], ...]
    ZOH: x+ = Phi x + P_u w_k + P_g
    FOH: x+ = Phi x + (P_u - Q_u / h) w_k + (Q_u / h) w_{k+1} + P_g

The exponential is a Taylor series with scaling and squaring, written in CasADi so that every
parameter of the SOCP and its derivative with respect to tf come from one expression (AD).
Without planet rotation the augmented matrix is nilpotent and the series is exact.

References
----------
C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23(3), 1978.
A&P 2007, Eq. 20-22 (the conservative thrust bounds, linearised about z0(t) = ln(m_wet - alpha
rho2 t)).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import PointMassLander

__all__ = ["Scaling", "choose_scaling", "discretization_function", "PARAM_NAMES"]

PARAM_NAMES = ("Phi", "Gm", "Gp", "cd", "mu1", "a", "b", "c1", "mu2", "c2", "zlo", "zhi")


@dataclass(frozen=True)
class Scaling:
    """Internal units: length L [m], speed V [m/s], time T = L/V [s], acceleration A = V/T."""

    L: float
    V: float
    ln_m_wet: float

    @property
    def T(self) -> float:
        return self.L / self.V

    @property
    def A(self) -> float:
        return self.V / self.T

    @property
    def state(self) -> np.ndarray:
        """Diagonal of the state scaling ``x_phys = D_x x~`` for ``[r, v, z]``."""
        return np.array([self.L] * 3 + [self.V] * 3 + [1.0])


def _pow10(x: float) -> float:
    return float(10.0 ** np.round(np.log10(x)))


def choose_scaling(problem: PoweredDescentProblem) -> Scaling:
    """Powers of ten near the problem's distance and speed (km and 100 m/s for Mars)."""
    dist = max(float(np.linalg.norm(problem.initial_position - problem.target)), 1.0)
    g = float(np.linalg.norm(problem.vehicle.gravity))
    speed = max(float(np.linalg.norm(problem.initial_velocity)), np.sqrt(g * dist), 1e-3)
    return Scaling(
        L=_pow10(dist), V=_pow10(speed), ln_m_wet=float(np.log(problem.vehicle.wet_mass))
    )


def _expm(M: ca.SX, terms: int = 14, squarings: int = 0) -> ca.SX:
    Ms = M / (2.0**squarings)
    out = ca.SX.eye(M.shape[0])
    term = ca.SX.eye(M.shape[0])
    for k in range(1, terms + 1):
        term = ca.mtimes(term, Ms) / k
        out = out + term
    for _ in range(squarings):
        out = ca.mtimes(out, out)
    return out


def discretization_function(
    problem: PoweredDescentProblem, scaling: Scaling, hold: str, tf_max: float
) -> ca.Function:
    """``(tf, z_init) -> (Phi, Gm, Gp, cd, mu1, a, b, c1, mu2, c2, zlo, zhi)``, all scaled.
    ``z_init = ln m0 -
    ln m_wet`` is the scaled log of the initial mass (0 for a plan from the wet mass).

    Shapes: Phi (7, 7); Gm, Gp (7, 4) (Gp = 0 for ZOH); cd (7, 1); the thrust-bound
    coefficients (n_w, 1) at the control nodes (n_w = N for ZOH, N + 1 for FOH); zlo, zhi
    (N + 1, 1). Thrust bounds (A&P Eq. 20-21 with delta = z - z0)::

        mu1 (1 - delta + delta^2 / 2) <= sigma <= mu2 (1 - delta),  mu_i = rho_i exp(-z0) / A
        written DPP-ready as  c1 - mu1 z + (a z - b)^2 <= sigma <= c2 - mu2 z

    with ``a = sqrt(mu1 / 2)``, ``b = a z0``, ``c_i = mu_i (1 + z0)``; and the mass bounds
    ``zlo = z0 <= z <= zhi = ln(m0 - alpha rho1 t)``, ``z0 = ln(m0 - alpha rho2 t)`` (m0 the
    initial mass). ``z0`` is clamped at ln m_dry (the expansions stay conservative for any
    expansion point with z >= z0).
    """
    veh = problem.vehicle
    N = problem.intervals
    A_c, B_c, c_c = PointMassLander(veh).log_mass_plant
    Dx = scaling.state
    T, Acc = scaling.T, scaling.A
    A_s = (A_c * Dx[None, :] / Dx[:, None]) * T
    B_s = (B_c * Acc / Dx[:, None]) * T
    c_s = c_c / Dx * T
    n, m = 7, 4
    B_ext = np.hstack([B_s, c_s[:, None]])
    q = B_ext.shape[1]
    M = np.zeros((n + 2 * q, n + 2 * q))
    M[:n, :n] = A_s
    M[:n, n : n + q] = B_ext
    M[n : n + q, n + q :] = np.eye(q)
    h_max = tf_max / (N * T)
    norm = np.linalg.norm(M, 1) * h_max
    squarings = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0

    tf = ca.SX.sym("tf")
    h = tf / (N * T)
    E = _expm(ca.DM(M) * h, squarings=squarings)
    Phi = E[:n, :n]
    P = E[:n, n : n + q]
    Q = E[:n, n + q :]
    if hold == "zoh":
        Gm, Gp = P[:, :m], ca.SX.zeros(n, m)
    else:
        Gm, Gp = P[:, :m] - Q[:, :m] / h, Q[:, :m] / h
    cd = P[:, m]

    t_nodes = ca.DM(np.arange(N + 1) / N) * tf
    n_w = N if hold == "zoh" else N + 1
    # Initial mass m0 = m_wet exp(z_init): a re-plan starts from the current (lighter) mass, so
    # the mass bounds and the thrust bounds' expansion point are rebased on it.
    z_init = ca.SX.sym("z_init")
    m0 = veh.wet_mass * ca.exp(z_init)
    m_lo = ca.fmax(m0 - veh.alpha * veh.thrust_max * t_nodes, veh.dry_mass)
    m_hi = ca.fmax(m0 - veh.alpha * veh.thrust_min * t_nodes, 1e-3 * veh.dry_mass)
    z0 = ca.log(m_lo) - scaling.ln_m_wet
    zhi = ca.log(m_hi) - scaling.ln_m_wet
    z0w = z0[:n_w]
    e0 = ca.exp(-(z0w + scaling.ln_m_wet)) / Acc
    mu1 = veh.thrust_min * e0
    mu2 = veh.thrust_max * e0
    a = ca.sqrt(mu1 / 2)
    return ca.Function(
        "discretize",
        [tf, z_init],
        [Phi, Gm, Gp, cd, mu1, a, a * z0w, mu1 * (1 + z0w), mu2, mu2 * (1 + z0w), z0, zhi],
        ["tf", "z_init"],
        list(PARAM_NAMES),
    )
