"""`Trajectory`: sampled states, controls and (optionally) costates on a time grid.

Array layout follows scipy: time on the last axis, ``x.shape == (n_x, N)``, ``t.shape == (N,)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ocp.errors import ProblemDefinitionError

__all__ = ["Dense", "Trajectory"]

#: A method's own interpolant between its nodes: ``dense(t) -> (x, u)`` or ``(x, u, p)`` for
#: times ``t`` of shape (M,) inside the grid, arrays of shape (n_x, M), (n_u, M), (n_x, M).
Dense = Callable[[np.ndarray], tuple[np.ndarray, ...]]


def _as_2d(name: str, value: np.ndarray | None, n_time: int) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n_time:
        raise ProblemDefinitionError(name, f"an array of shape (n, {n_time})", arr.shape)
    if not np.all(np.isfinite(arr)):
        raise ProblemDefinitionError(name, "finite values (no NaN or inf)", "non-finite entries")
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class Trajectory:
    """States, controls and costates sampled on a non-decreasing time grid.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Time [s], non-decreasing (a repeated instant marks a phase boundary or a switch).
    x : ndarray, shape (n_x, N)
        States, in the units of ``state_units``.
    u : ndarray, shape (n_u, N)
        Controls, in the units of ``control_units``.
    costate : ndarray, shape (n_x, N), optional
        Costate ``p`` with the library's convention: minimisation, ``H = L + p^T f``, so that
        ``p(t) = dV/dx`` along the optimum (LQR: ``p = 2 S x``).
    state_names, control_names, state_units, control_units : tuple of str
        Labels; empty tuples mean "x0, x1, ..." and no unit.
    meta : dict
        Free-form annotations of the producing method.
    dense : callable, optional
        The producing method's own interpolant (`Dense`): ``dense(t) -> (x, u)`` or
        ``(x, u, p)``, e.g. ``solve_bvp``'s C1 cubic for collocation or each arc's control law
        for the multi-arc solver. Evaluation between the nodes (`__call__`, `control_at`,
        `costate_at`, `resample`) goes through it; without it, through linear interpolation
        of the samples (the costate too when ``dense`` returns no costate). It is not
        pickled: a copy sent to another process interpolates linearly.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    costate: np.ndarray | None = None
    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    control_units: tuple[str, ...] = ()
    meta: dict = field(default_factory=dict)
    dense: Dense | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.dense is not None and not callable(self.dense):
            raise ProblemDefinitionError("dense", "a callable t -> (x, u[, p]) or None", self.dense)
        t = np.asarray(self.t, dtype=float).ravel()
        if t.size < 2:
            raise ProblemDefinitionError("t", "at least two time points", t.size)
        if not np.all(np.isfinite(t)):
            raise ProblemDefinitionError("t", "finite times", "non-finite entries")
        if np.any(np.diff(t) < 0):
            raise ProblemDefinitionError("t", "a non-decreasing time grid", "decreasing times")
        object.__setattr__(self, "t", t)
        for name in ("x", "u", "costate"):
            object.__setattr__(self, name, _as_2d(name, getattr(self, name), t.size))
        if self.costate is not None and self.costate.shape != self.x.shape:
            raise ProblemDefinitionError("costate", f"shape {self.x.shape}", self.costate.shape)
        for names, arr, label in (
            (self.state_names, self.x, "state_names"),
            (self.control_names, self.u, "control_names"),
            (self.state_units, self.x, "state_units"),
            (self.control_units, self.u, "control_units"),
        ):
            if names and len(names) != arr.shape[0]:
                raise ProblemDefinitionError(label, f"{arr.shape[0]} labels", names)

    @classmethod
    def labelled(cls, source, *, t, x, u, costate=None, meta=None, dense=None) -> Trajectory:
        """A trajectory carrying the state/control names and units of ``source``.

        ``source`` is anything with ``state_names``, ``control_names``, ``state_units`` and
        ``control_units`` (a problem, a model, another trajectory); ``dense`` as in the class.

        Parameters
        ----------
        source : object
            Where the labels come from.
        t : ndarray, shape (N,)
            Time [s].
        x : ndarray, shape (n_x, N)
        u : ndarray, shape (n_u, N)
        costate : ndarray, shape (n_x, N), optional
            ``p = dV/dx`` (``H = L + p^T f``).
        meta : dict, optional
            Annotations (copied).
        dense : callable, optional
            The producing method's interpolant.

        Returns
        -------
        Trajectory
        """
        return cls(
            t=t,
            x=x,
            u=u,
            costate=costate,
            state_names=source.state_names,
            control_names=source.control_names,
            state_units=source.state_units,
            control_units=source.control_units,
            meta={} if meta is None else dict(meta),
            dense=dense,
        )

    @classmethod
    def concatenate(cls, pieces, *, starts=None, meta=None) -> Trajectory:
        """The pieces one after the other, each shifted to start at its entry of ``starts``.

        Parameters
        ----------
        pieces : sequence of Trajectory
            At least one; the same states and controls (names and units of the first).
        starts : sequence of float, optional
            Start time [s] of each piece on the joint clock (default: each piece starts where
            the previous one ends, the first at its own ``t0``).
        meta : dict, optional
            The joint trajectory's ``meta``.

        Returns
        -------
        Trajectory
            Every sample of every piece; a boundary instant appears twice (the value at the
            end of one piece, then at the start of the next), which marks it as a phase
            boundary. The costate is joined when every piece has one, else None. The joint
            trajectory interpolates linearly: the pieces' own interpolants are not joined.

        Raises
        ------
        ProblemDefinitionError
            No pieces, pieces of different state or control dimension, or ``starts`` of the
            wrong length.
        """
        pieces = list(pieces)
        if not pieces:
            raise ProblemDefinitionError("pieces", "at least one Trajectory", 0)
        first = pieces[0]
        if any((p.n_x, p.n_u) != (first.n_x, first.n_u) for p in pieces):
            dims = [(p.n_x, p.n_u) for p in pieces]
            raise ProblemDefinitionError("pieces", "one (n_x, n_u) for every piece", dims)
        if starts is None:
            starts, clock = [], first.t0
            for p in pieces:
                starts.append(clock)
                clock += p.tf - p.t0
        elif len(starts) != len(pieces):
            raise ProblemDefinitionError("starts", f"{len(pieces)} start times", len(starts))
        joined = all(p.costate is not None for p in pieces)
        return cls.labelled(
            first,
            t=np.concatenate([p.t - p.t0 + s for p, s in zip(pieces, starts)]),
            x=np.hstack([p.x for p in pieces]),
            u=np.hstack([p.u for p in pieces]),
            costate=np.hstack([p.costate for p in pieces]) if joined else None,
            meta=meta,
        )

    # -- pickling ------------------------------------------------------------------------
    def __getstate__(self) -> dict:
        # ``dense`` is a closure over the producing solver's state, which does not pickle; a
        # trajectory sent to another process (``lander crosscheck --jobs``, a campaign worker)
        # keeps its samples and interpolates them linearly there.
        return {**self.__dict__, "dense": None}

    def __setstate__(self, state: dict) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)

    # -- shape ---------------------------------------------------------------------------
    @property
    def n_x(self) -> int:
        return self.x.shape[0]

    @property
    def n_u(self) -> int:
        return self.u.shape[0]

    @property
    def t0(self) -> float:
        return float(self.t[0])

    @property
    def tf(self) -> float:
        return float(self.t[-1])

    # -- interpolation -------------------------------------------------------------------
    @property
    def interpolation(self) -> str:
        """``"dense"`` (the producing method's own interpolant) or ``"linear"``."""
        return "linear" if self.dense is None else "dense"

    @staticmethod
    def _interp(t_grid: np.ndarray, values: np.ndarray, t: np.ndarray | float) -> np.ndarray:
        tq = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.vstack([np.interp(tq, t_grid, row) for row in values])
        return out[:, 0] if np.ndim(t) == 0 else out

    def _dense(self, t: np.ndarray | float, part: int) -> np.ndarray | None:
        """Part ``part`` (0 x, 1 u, 2 p) of the dense interpolant at ``t`` (clipped to the
        grid, as the linear interpolation clamps), None when there is none for that part."""
        if self.dense is None:
            return None
        tq = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.t0, self.tf)
        parts = self.dense(tq)
        if part >= len(parts):
            return None
        out = np.asarray(parts[part], dtype=float).reshape(-1, tq.size)
        return out[:, 0] if np.ndim(t) == 0 else out

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """State at ``t`` by the method's interpolant (`interpolation`), shape (n_x,) or
        (n_x, len(t))."""
        out = self._dense(t, 0)
        return self._interp(self.t, self.x, t) if out is None else out

    def control_at(self, t: np.ndarray | float) -> np.ndarray:
        """Control at ``t`` by the method's interpolant, shape (n_u,) or (n_u, len(t)).

        Parameters
        ----------
        t : float or ndarray, shape (M,)
            Time(s) [s]; clamped to ``[t0, tf]``.

        Returns
        -------
        ndarray
            Shape (n_u,) for a scalar ``t``, else (n_u, M); ``dense``'s control when the
            trajectory has one, else linear interpolation of the samples.
        """
        out = self._dense(t, 1)
        return self._interp(self.t, self.u, t) if out is None else out

    def costate_at(self, t: np.ndarray | float) -> np.ndarray:
        """Costate at ``t`` (the method's interpolant when it gives one, else linear); raises
        if the trajectory has none.

        Parameters
        ----------
        t : float or ndarray, shape (M,)
            Time(s) [s]; clamped to ``[t0, tf]``.

        Returns
        -------
        ndarray
            ``p(t)``, shape (n_x,) for a scalar ``t``, else (n_x, M); convention: minimisation,
            ``H = L + p^T f``, ``p = dV/dx``.

        Raises
        ------
        ValueError
            The trajectory carries no costate.
        """
        if self.costate is None:
            raise ValueError("this trajectory carries no costate")
        out = self._dense(t, 2)
        return self._interp(self.t, self.costate, t) if out is None else out

    def resample(self, t: np.ndarray) -> Trajectory:
        """The same trajectory evaluated on the grid ``t`` (by `interpolation`); it keeps the
        interpolant.

        Parameters
        ----------
        t : ndarray, shape (M,)
            The new time grid [s].

        Returns
        -------
        Trajectory
            States (n_x, M), controls (n_u, M) and the costate (n_x, M) when present, with the
            same labels, ``meta`` and ``dense``.
        """
        t = np.asarray(t, dtype=float)
        if self.dense is None:
            x, u = self._interp(self.t, self.x, t), self._interp(self.t, self.u, t)
            p = None if self.costate is None else self._interp(self.t, self.costate, t)
        else:  # one call of the interpolant for every part
            parts = self.dense(np.clip(np.atleast_1d(t), self.t0, self.tf))
            x, u = parts[0], parts[1]
            p = (
                None
                if self.costate is None
                else (parts[2] if len(parts) > 2 else self._interp(self.t, self.costate, t))
            )
        return Trajectory.labelled(
            self, t=t, x=x, u=u, costate=p, meta=self.meta, dense=self.dense
        )  # fmt: skip

    def to_dict(self) -> dict[str, np.ndarray]:
        """Arrays by name, for ``np.savez`` (costate included when present).

        Returns
        -------
        dict of str to ndarray
            ``"t"`` (N,), ``"x"`` (n_x, N), ``"u"`` (n_u, N) and ``"costate"`` (n_x, N).
        """
        out = {"t": self.t, "x": self.x, "u": self.u}
        if self.costate is not None:
            out["costate"] = self.costate
        return out
