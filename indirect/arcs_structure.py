"""The arc structure of an extremal: which control law holds on which interval.

An `ArcStructure` is the sequence of `Arc` entries ``[t_start, t_end]`` covering ``[0, tf]``,
each with one law per control channel and, on a boundary arc, the path constraint it rides,
plus the `TouchPoint` entries where a path constraint is touched at an isolated instant. It
is plain frozen data: print it, edit it with `dataclasses.replace`, and pass it to
`indirect.multiarc.solve_multiarc`.

Channel laws (the vocabulary of the multi-arc solver):

* ``"upper"`` / ``"lower"``: a bang arc of an affine channel, ``u_i`` at its bound
  (the switching function ``S_i = dH/du_i`` negative / positive);
* ``"singular"``: ``S_i`` vanishes on an interval, ``u_i`` follows the singular law
  (`indirect.singular`);
* ``"interior"``: the pointwise minimiser of H (a quadratic channel, box-projected);
* ``"boundary"``: ``u_i`` is fixed by a state constraint riding its boundary
  (`indirect.state_constraints`).

`detect_arc_structure` reads the structure off a trajectory with a costate, e.g. a direct
solution with its costate recovered from the NLP multipliers (`crosscheck.arcs`): a channel is
singular where ``|S_i|`` stays below ``singular_tol * max |S_i|`` for at least ``min_nodes``
nodes (direct solutions chatter there, so the control value cannot tell), bang where it sits
at a bound with S of the matching sign (every channel of an `indirect.SwitchedMinimiser` is
``"upper"`` where its S < 0, ``"lower"`` where S > 0); a path constraint is on a boundary arc
where ``g >= -active_tol * (max g - min g)`` over at least ``min_nodes`` nodes spanning
``min_nodes - 1`` of the longest grid steps, touched where it is active over less (or where
such a run's entry and exit fall within a grid step of each other between arcs of one law: a
touch read on a fine or clustered grid). Junction times are placed where S crosses zero
(linear interpolation) for bang-bang switches, at the impulse-weighted mean of the path
impulses near the entry/exit of a boundary arc (at the first/last active node without
impulses), and at the first/last node of a label otherwise; a
touch time is the impulse-weighted mean of its active nodes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from indirect.pmp import PMPSystem
from indirect.state_constraints import constraint_order
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.trajectory import Trajectory

__all__ = ["LAWS", "Arc", "ArcStructure", "TouchPoint", "detect_arc_structure"]

LAWS = ("upper", "lower", "interior", "singular", "boundary")


@dataclass(frozen=True)
class Arc:
    """One arc ``[t_start, t_end]`` [s] with a law per control channel (see `LAWS`).

    ``constraint`` is the index of the path constraint ridden on a boundary arc (else None).

    Parameters
    ----------
    t_start, t_end : float
        The arc's ends [s], finite, ``t_end >= t_start``.
    controls : tuple of str
        One law per control channel, each among `LAWS`: ``"upper"`` / ``"lower"`` (the box
        bound, or a `SwitchedMinimiser`'s branch), ``"interior"`` (the pointwise minimiser),
        ``"singular"`` (the singular law by AD) or ``"boundary"`` (the law that keeps the
        path constraint ``constraint`` active).
    constraint : int, optional
        Required exactly when a channel is ``"boundary"``.
    """

    t_start: float
    t_end: float
    controls: tuple[str, ...]
    constraint: int | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.t_start) and np.isfinite(self.t_end)):
            raise ProblemDefinitionError("arc times", "finite times", (self.t_start, self.t_end))
        if self.t_end < self.t_start:
            raise ProblemDefinitionError(
                "arc.t_end", f"t_end >= t_start = {self.t_start}", self.t_end
            )
        bad = [c for c in self.controls if c not in LAWS]
        if bad:
            raise ProblemDefinitionError("arc.controls", f"laws among {LAWS}", bad)
        if ("boundary" in self.controls) != (self.constraint is not None):
            raise ProblemDefinitionError(
                "arc.constraint",
                "a constraint index exactly when a channel is 'boundary'",
                (self.controls, self.constraint),
            )

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


@dataclass(frozen=True)
class TouchPoint:
    """A path constraint ``constraint`` touched at the isolated instant ``t`` [s].

    Parameters
    ----------
    t : float
        The (estimated) touch time [s], inside (0, tf).
    constraint : int
        The index of the path constraint.
    """

    t: float
    constraint: int


@dataclass(frozen=True)
class ArcStructure:
    """Arcs covering ``[0, tf]`` in order, and touch points.

    Parameters
    ----------
    arcs : tuple of Arc
        Contiguous: ``arcs[k].t_end == arcs[k + 1].t_start``.
    touch_points : tuple of TouchPoint
    control_names, constraint_names : tuple of str
        Labels for printing.
    """

    arcs: tuple[Arc, ...]
    touch_points: tuple[TouchPoint, ...] = ()
    control_names: tuple[str, ...] = ()
    constraint_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.arcs:
            raise ProblemDefinitionError("arcs", "at least one Arc", self.arcs)
        n_u = len(self.arcs[0].controls)
        for a, b in zip(self.arcs, self.arcs[1:]):
            if not np.isclose(a.t_end, b.t_start, rtol=0, atol=1e-12 * max(1.0, b.t_start)):
                raise ProblemDefinitionError(
                    "arcs", "contiguous arcs (t_end of one = t_start of the next)", (a, b)
                )
        if any(len(a.controls) != n_u for a in self.arcs):
            raise ProblemDefinitionError("arcs", f"{n_u} channel laws on every arc", self.arcs)
        for tp in self.touch_points:
            if not self.arcs[0].t_start < tp.t < self.arcs[-1].t_end:
                raise ProblemDefinitionError("touch_points", "instants inside (0, tf)", tp.t)

    # ------------------------------------------------------------------------------------
    @property
    def tf(self) -> float:
        return self.arcs[-1].t_end

    @property
    def junction_times(self) -> tuple[float, ...]:
        """Interior arc boundaries, in order (touch points not included)."""
        return tuple(a.t_end for a in self.arcs[:-1])

    def laws(self, channel: int) -> tuple[str, ...]:
        """The sequence of laws of one channel (consecutive repeats merged).

        Parameters
        ----------
        channel : int
            The control channel.

        Returns
        -------
        tuple of str
            E.g. ``("upper", "singular", "lower")``.
        """
        out: list[str] = []
        for a in self.arcs:
            if not out or out[-1] != a.controls[channel]:
                out.append(a.controls[channel])
        return tuple(out)

    def with_junction_times(self, times: ArrayLike, tf: float | None = None) -> ArcStructure:
        """The same laws with new junction times (and final time).

        Parameters
        ----------
        times : array_like, shape (len(arcs) - 1,)
            The interior arc boundaries [s], in order.
        tf : float, optional
            A new final time [s] (default the current one).

        Returns
        -------
        ArcStructure
            Touch points and labels unchanged.

        Raises
        ------
        ProblemDefinitionError
            A wrong number of junction times.
        """
        junctions = [float(t) for t in np.ravel(times)]
        if len(junctions) != len(self.arcs) - 1:
            raise ProblemDefinitionError("times", f"{len(self.arcs) - 1} junction times", times)
        edges = [self.arcs[0].t_start, *junctions, self.tf if tf is None else float(tf)]
        arcs = tuple(
            replace(a, t_start=edges[k], t_end=edges[k + 1]) for k, a in enumerate(self.arcs)
        )
        return replace(self, arcs=arcs)

    def __str__(self) -> str:
        names = self.control_names or tuple(f"u{i}" for i in range(len(self.arcs[0].controls)))
        cnames = self.constraint_names
        lines = [f"{'t_start':>12} {'t_end':>12}  " + "  ".join(f"{n:>9}" for n in names)]
        for a in self.arcs:
            row = f"{a.t_start:12.6g} {a.t_end:12.6g}  " + "  ".join(f"{c:>9}" for c in a.controls)
            if a.constraint is not None:
                label = cnames[a.constraint] if cnames else f"g{a.constraint}"
                row += f"   on {label}"
            lines.append(row)
        for tp in self.touch_points:
            label = cnames[tp.constraint] if cnames else f"g{tp.constraint}"
            lines.append(f"touch point of {label} at t = {tp.t:.6g}")
        return "\n".join(lines)


# ----------------------------------------------------------------------------------------
def detect_arc_structure(
    pmp: PMPSystem,
    trajectory: Trajectory,
    *,
    impulses: tuple[np.ndarray, np.ndarray] | None = None,
    singular_tol: float = 5e-3,
    active_tol: float = 1e-4,
    bound_tol: float = 1e-6,
    min_nodes: int = 4,
) -> ArcStructure:
    """Read the arc structure off a trajectory that carries a costate.

    Parameters
    ----------
    pmp : PMPSystem
        Of the problem the trajectory solves (its switching functions and path constraints).
    trajectory : Trajectory
        ``t`` (N,), ``x`` (n_x, N), ``u`` (n_u, N), ``costate`` (n_x, N) (the library's
        convention ``H = L + p^T f``).
    impulses : (t_j (M,), J_j (n_x, M)), optional
        Costate impulses of the path multipliers (`crosscheck.recover_costate`); they weight
        the touch-point times.
    singular_tol : float
        ``|S_i| <= singular_tol * max_t |S_i|`` marks a node singular for channel i.
    active_tol : float
        ``g >= -active_tol * (max g - min g)`` marks a node active for a path constraint.
    bound_tol : float
        Relative distance to a bound below which a control counts as saturated.
    min_nodes : int
        Shortest run of singular (active) nodes taken as a singular (boundary) arc; shorter
        runs of a constraint are touch points, shorter runs of a channel label are merged into
        their neighbours.

    Returns
    -------
    ArcStructure
    """
    if trajectory.costate is None:
        raise ProblemDefinitionError("trajectory.costate", "a trajectory with a costate", None)
    prob = pmp.problem
    t, x, u, lam = trajectory.t, trajectory.x, trajectory.u, trajectory.costate
    pv = prob.parameter_values
    S_all = evaluate_on_grid(pmp.switching, t, x, lam, pv)[0] if pmp.structure.affine_channels \
        else None  # fmt: skip
    S_sup = None
    if pmp.supplied_switching is not None:
        S_sup = evaluate_on_grid(pmp.supplied_switching, t, x, lam, pv)[0][0]
    labels = [_channel_labels(pmp, i, t, x, u, lam, singular_tol, bound_tol, S_sup) for i in
              range(prob.n_u)]  # fmt: skip
    boundary, touches = _constraint_runs(prob, t, x, u, impulses, active_tol, min_nodes)
    ridden = []  # the runs that label a channel (a mixed constraint's run does not)
    for c, (k0, k1) in boundary:
        for channel, lab in enumerate(labels):
            if prob.n_u == 1 or _constraint_moves(prob, c, channel):
                lab[k0 : k1 + 1] = ["boundary"] * (k1 - k0 + 1)
                ridden.append((c, (k0, k1)))
                break
    labels = [_merge_short(lab, min_nodes) for lab in labels]
    # arcs: cut wherever some channel's label changes
    cuts = sorted({k for lab in labels for k in range(1, t.size) if lab[k] != lab[k - 1]})
    edges = [0, *cuts, t.size]
    times = [t[0]]
    for k in cuts:
        times.append(_junction_time(pmp, labels, S_all, t, k, impulses, S_sup))
    times.append(t[-1])
    arcs = []
    for a in range(len(edges) - 1):
        k = edges[a]
        controls = tuple(lab[k] for lab in labels)
        constraint = None
        if "boundary" in controls:
            constraint = next(c for c, (k0, k1) in ridden if k0 <= k <= k1)
        arcs.append(Arc(float(times[a]), float(times[a + 1]), controls, constraint))
    arcs, touches = _collapse_touches(arcs, touches, float(np.max(np.diff(t))))
    return ArcStructure(
        arcs=tuple(arcs),
        touch_points=tuple(touches),
        control_names=prob.control_names,
        constraint_names=prob.path_constraint_names,
    )


def _channel_labels(pmp, i, t, x, u, lam, singular_tol, bound_tol, S_sup=None) -> list[str]:
    prob = pmp.problem
    if pmp.structure.kinds[i] == "supplied" and S_sup is not None:
        # a `SwitchedMinimiser`: every supplied channel follows the one law its S selects
        return list(np.where(S_sup < 0, "upper", "lower").astype(object))
    lo, hi = prob.control_lower[i], prob.control_upper[i]
    span = (hi - lo) if np.isfinite(hi - lo) else 1.0 + np.max(np.abs(u[i]))
    at_hi = np.isfinite(hi) & (u[i] >= hi - bound_tol * span)
    at_lo = np.isfinite(lo) & (u[i] <= lo + bound_tol * span)
    if pmp.structure.kinds[i] != "affine":
        return ["interior"] * t.size
    row = pmp.structure.affine_channels.index(i)
    S = evaluate_on_grid(pmp.switching, t, x, lam, prob.parameter_values)[0][row]
    small = np.abs(S) <= singular_tol * max(np.max(np.abs(S)), 1e-300)
    out = np.where(S < 0, "upper", "lower").astype(object)
    out[small] = "singular"
    # a bang channel's control confirms its sign where S is not small; where it disagrees
    # (a direct solution's corner node), the control decides
    out[~small & at_hi] = "upper"
    out[~small & at_lo] = "lower"
    return list(out)


def _merge_short(lab: list[str], min_nodes: int) -> list[str]:
    """Runs shorter than min_nodes (not at the ends) take the label of the longer neighbour."""
    lab = list(lab)
    changed = True
    while changed:
        changed = False
        runs = _runs(lab)
        for r, (k0, k1, value) in enumerate(runs):
            if k1 - k0 + 1 >= min_nodes or len(runs) == 1 or value == "boundary":
                continue
            if r == 0 or r == len(runs) - 1:
                if k1 - k0 + 1 >= 2:
                    continue
            left = runs[r - 1] if r > 0 else None
            right = runs[r + 1] if r + 1 < len(runs) else None
            nb = max((n for n in (left, right) if n), key=lambda n: n[1] - n[0])
            lab[k0 : k1 + 1] = [nb[2]] * (k1 - k0 + 1)
            changed = True
            break
    return lab


def _runs(lab) -> list[tuple[int, int, str]]:
    runs, k0 = [], 0
    for k in range(1, len(lab) + 1):
        if k == len(lab) or lab[k] != lab[k0]:
            runs.append((k0, k - 1, lab[k0]))
            k0 = k
    return runs


def _constraint_runs(prob, t, x, u, impulses, active_tol, min_nodes):
    n_g = prob.path_constraints.shape[0]
    if not n_g:
        return [], []
    g = evaluate_on_grid(prob.functions.g, t, x, u, prob.parameter_values)[0]
    boundary, touches = [], []
    # a boundary arc must also last min_nodes - 1 of the longest steps: a touch point of a
    # dense grid (Radau's clustered points) spans several nodes within one mesh interval
    min_duration = (min_nodes - 1) * float(np.max(np.diff(t)))
    for c in range(n_g):
        # relative to the range of g: an interior-point solution sits a barrier-sized slack
        # inside a boundary arc (1e-5 on Bryson-Denham at IPOPT's default tolerance)
        span = float(np.max(g[c]) - np.min(g[c]))
        active = g[c] >= -active_tol * max(span, 1e-300)
        for k0, k1, on in _runs(list(active)):
            if not on:
                continue
            if k1 - k0 + 1 >= min_nodes and t[k1] - t[k0] >= min_duration:
                boundary.append((c, (k0, k1)))
            elif 0 < k0 and k1 < t.size - 1:
                touches.append(TouchPoint(_touch_time(t, k0, k1, impulses), c))
    return boundary, touches


def _collapse_touches(arcs, touches, step):
    """A boundary arc shorter than a grid step between two arcs of one law is a touch point.

    Near a touch of an order-2 constraint g stays within the activity tolerance for a while
    (``g ~ -c (t - t_touch)^2``), so a fine or clustered grid (Radau) holds enough active
    nodes for a run; its entry and exit are then both read at the one impulse peak.
    """
    arcs, touches = list(arcs), list(touches)
    k = 1
    while k < len(arcs) - 1:
        a, b, c = arcs[k - 1], arcs[k], arcs[k + 1]
        if b.constraint is not None and b.duration < step and a.controls == c.controls:
            touches.append(TouchPoint(0.5 * (b.t_start + b.t_end), b.constraint))
            arcs[k - 1 : k + 2] = [replace(a, t_end=c.t_end)]
            continue
        k += 1
    return arcs, sorted(touches, key=lambda tp: tp.t)


def _touch_time(t, k0, k1, impulses) -> float:
    if impulses is not None and impulses[0].size:
        t_j, J_j = impulses
        sel = (t_j >= t[max(k0 - 1, 0)]) & (t_j <= t[min(k1 + 1, t.size - 1)])
        w = np.linalg.norm(J_j[:, sel], axis=0)
        if sel.any() and w.sum() > 0:
            return float(np.sum(w * t_j[sel]) / w.sum())
    return float(np.mean(t[k0 : k1 + 1]))


def _constraint_moves(prob, c, channel) -> bool:
    """True when the constraint's time derivatives reach control ``channel`` (order by AD)."""
    try:
        order = constraint_order(prob, c)
    except ProblemDefinitionError:
        return False
    return channel in order.channels


def _junction_time(pmp, labels, S_all, t, k, impulses=None, S_sup=None) -> float:
    """Time of the label change between nodes k-1 and k."""
    changed = [i for i, lab in enumerate(labels) if lab[k] != lab[k - 1]]
    for i in changed:
        pair = {labels[i][k - 1], labels[i][k]}
        if pair != {"upper", "lower"}:
            continue
        if pmp.structure.kinds[i] == "supplied" and S_sup is not None:
            S = S_sup
        elif S_all is not None and i in pmp.structure.affine_channels:
            S = S_all[pmp.structure.affine_channels.index(i)]
        else:
            continue
        s0, s1 = S[k - 1], S[k]
        if s0 != s1 and s0 * s1 <= 0:
            return float(t[k - 1] + (t[k] - t[k - 1]) * s0 / (s0 - s1))
    for i in changed:
        if labels[i][k] == "boundary":  # entry at the first active node
            return _impulse_time(t, float(t[k]), impulses)
        if labels[i][k - 1] == "boundary":  # exit at the last active node
            return _impulse_time(t, float(t[k - 1]), impulses)
    return float(0.5 * (t[k - 1] + t[k]))


def _impulse_time(t, guess: float, impulses) -> float:
    """A boundary junction refined to the impulse-weighted mean of the impulses near it.

    The costate jump ``eta dg/dx`` of an entry or exit is one impulse of the state
    constraint's measure; a direct solution spreads it over the few points of the interval
    that holds the junction, while the first (last) active node can sit a barrier-sized
    slack and a step or two away. The mean of the impulses within 1.5 of the longest steps
    of the largest one near ``guess`` (within 3 steps) locates it within the interval (on
    the multiplier's own distributed part on the arc, O(h) weight against eta, the bias is
    O(h^2)). No impulses: ``guess``.
    """
    if impulses is None or not impulses[0].size:
        return guess
    t_j, J_j = impulses
    step = float(np.max(np.diff(t)))
    w = np.linalg.norm(J_j, axis=0)
    near = np.abs(t_j - guess) <= 3.0 * step
    if not near.any() or w[near].max() <= 0:
        return guess
    peak = t_j[near][np.argmax(w[near])]
    sel = np.abs(t_j - peak) <= 1.5 * step
    return float(np.sum(w[sel] * t_j[sel]) / w[sel].sum())
