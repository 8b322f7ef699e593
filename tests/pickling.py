"""Helpers of the pickling tests: a round trip, and a field-by-field comparison that is exact.

`assert_same` walks two objects together: arrays must match bit for bit (dtype, shape and
bytes), floats by their repr (so -0.0 != 0.0 and NaN == NaN), CasADi Functions by their
serialisation, problems by the Function of all their expressions (the same numerics) and
their other fields. The parts a class documents as not pickled (`DROPPED`) must come back as
None or be absent; everything else must be there and equal.
"""

from __future__ import annotations

import enum
import functools
import pickle
import types
from typing import Any

import casadi as ca
import numpy as np

from guidance.direct.transcription import DirectTranscription
from indirect.multiarc import MultiArcResult
from indirect.pmp import PMPSystem
from indirect.riccati import RiccatiSweep
from ocp.problem import FreeTime, OptimalControlProblem, TerminalManifold
from ocp.result import SolveResult
from ocp.trajectory import Trajectory

# attributes each class documents as dropped on pickling (None or absent after the round trip)
DROPPED: dict[type, tuple[str, ...]] = {
    Trajectory: ("dense",),
    MultiArcResult: ("interpolant",),
    RiccatiSweep: ("_law_function", "_law_constant", "_law_cache"),
    OptimalControlProblem: ("functions", "derived"),
    SolveResult: ("derived",),
}
# objects rebuilt from what they are built from: compared by those attributes only
BUILT_FROM: dict[type, tuple[str, ...]] = {
    DirectTranscription: ("problem", "method", "options"),
    PMPSystem: ("problem", "smoothing", "minimiser", "singular_controls"),
}


def round_trip(obj: Any) -> Any:
    """``pickle.loads(pickle.dumps(obj))`` with the default protocol."""
    return pickle.loads(pickle.dumps(obj))


def problem_function(problem: OptimalControlProblem) -> ca.Function:
    """Every expression of ``problem`` as one Function of its symbols (same name every time)."""
    return ca.Function(
        "problem",
        [problem.time, problem.state, problem.control, problem.parameters],
        [
            problem.dynamics,
            problem.running_cost,
            problem.terminal_cost,
            problem.path_constraints,
            problem.terminal_expression,
        ],
    )


def assert_same(a: Any, b: Any, path: str = "obj", _seen: set | None = None) -> None:
    """Raise AssertionError (naming the first differing path) unless ``b`` equals ``a``."""
    seen = set() if _seen is None else _seen
    if (id(a), id(b)) in seen:
        return
    seen.add((id(a), id(b)))
    assert type(a) is type(b), f"{path}: {type(a).__name__} became {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{path}: {a.dtype}{a.shape}"
        if a.dtype == object:
            for k, (u, v) in enumerate(zip(a.ravel(), b.ravel())):
                assert_same(u, v, f"{path}.flat[{k}]", seen)
        else:
            assert a.tobytes() == b.tobytes(), f"{path}: arrays differ"
    elif isinstance(a, (float, np.floating)):
        assert repr(a) == repr(b), f"{path}: {a!r} != {b!r}"
    elif a is None or isinstance(a, (bool, int, str, bytes, complex, enum.Enum, np.generic)):
        assert a == b, f"{path}: {a!r} != {b!r}"
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{path}: keys {list(a)} != {list(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}[{k!r}]", seen)
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{path}: length {len(a)} != {len(b)}"
        for k, (u, v) in enumerate(zip(a, b)):
            assert_same(u, v, f"{path}[{k}]", seen)
    elif isinstance(a, ca.Function):
        assert a.serialize() == b.serialize(), f"{path}: Functions differ"
    elif isinstance(a, (ca.SX, ca.MX, ca.DM)):
        assert str(a) == str(b), f"{path}: {a} != {b}"
    elif isinstance(a, functools.partial):
        assert a.func is b.func, f"{path}: partial of another function"
        assert_same((a.args, a.keywords), (b.args, b.keywords), f"{path}.args", seen)
    elif isinstance(a, OptimalControlProblem):
        fa, fb = problem_function(a), problem_function(b)
        assert fa.serialize() == fb.serialize(), f"{path}: the expressions differ"
        assert ca.depends_on(b.dynamics, b.state), f"{path}: dynamics lost their state"
        _same_attributes(a, b, path, seen, skip=_casadi_fields(a))
    elif isinstance(a, TerminalManifold):
        assert str(a.expression) == str(b.expression), f"{path}.expression"
        assert a.names == b.names, f"{path}.names"
    elif isinstance(a, (types.FunctionType, types.BuiltinFunctionType, type)):
        assert a is b, f"{path}: another callable"
    elif type(a) in BUILT_FROM:
        for name in BUILT_FROM[type(a)]:
            assert_same(getattr(a, name), getattr(b, name), f"{path}.{name}", seen)
    elif hasattr(a, "__dict__"):
        _same_attributes(a, b, path, seen)
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def _casadi_fields(problem: OptimalControlProblem) -> tuple[str, ...]:
    return tuple(k for k, v in vars(problem).items() if isinstance(v, (ca.SX, ca.MX)))


def _same_attributes(a: Any, b: Any, path: str, seen: set, skip: tuple[str, ...] = ()) -> None:
    dropped = next((v for k, v in DROPPED.items() if isinstance(a, k)), ())
    for name in dropped:
        # absent, None, or (a `derived` record) empty
        assert not getattr(b, "__dict__", {}).get(name), f"{path}.{name} was pickled"
    keys = [k for k in vars(a) if k not in dropped and k not in skip]
    missing = [k for k in keys if k not in vars(b)]
    assert not missing, f"{path}: lost {missing}"
    for name in keys:
        assert_same(vars(a)[name], vars(b)[name], f"{path}.{name}", seen)


def user_problem(speed_limit: float = 0.9) -> OptimalControlProblem:
    """A user's problem (no catalogue name): a cart with a parametrised drag, a free final
    time, a terminal manifold and a speed limit (active at 0.6, inactive at 0.9).

    ``J = integral 1 + u^2 dt``, ``x' = v, v' = u - c v^2`` (c = 0.2 a parameter), from rest at 0
    to rest at 1, ``|u| <= 2``, ``v <= speed_limit``, ``tf`` free in [0.5, 5] s.
    """
    x, u, t, c = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("t"), ca.SX.sym("c")
    return OptimalControlProblem(
        name="user-cart",
        state=x,
        control=u,
        time=t,
        parameters=c,
        parameter_values=[0.2],
        dynamics=ca.vertcat(x[1], u - c * x[1] * x[1]),
        running_cost=1.0 + u**2,
        initial_state=[0.0, 0.0],
        final_time=FreeTime(guess=2.0, bounds=(0.5, 5.0)),
        terminal=TerminalManifold(
            expression=ca.vertcat(x[0] - 1.0, x[1]), names=("at_target", "at_rest")
        ),
        control_lower=[-2.0],
        control_upper=[2.0],
        path_constraints=x[1] - speed_limit,
        path_constraint_names=("speed",),
        state_names=("position", "velocity"),
        control_names=("force",),
        meta={"owner": "a user"},
    )
