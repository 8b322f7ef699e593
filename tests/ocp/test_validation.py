"""The malformed problems of issue 13, each rejected with the *right* field named.

Every case here was, before the fix, either blamed on another field (``parameters=2*p``,
``control=x``, an MX time with an SX state, a duplicated state symbol were all reported as
``dynamics`` "free symbols"; ``wet_mass=True`` was blamed on ``dry_mass``), a raw CasADi /
numpy exception, or silently accepted (``control_lower=[inf]``, NaN/inf constants,
``TargetState(indices=(0.7,))`` becoming 0, a complex ``x0`` losing its imaginary part,
booleans and strings read as numbers).
"""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

from ocp import (
    FixedTime,
    FreeTime,
    OptimalControlProblem,
    ProblemDefinitionError,
    TargetState,
    TerminalManifold,
)
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import PointMassParameters

X = ca.SX.sym("x", 2)
U = ca.SX.sym("u", 1)
P = ca.SX.sym("p", 1)


def _problem(**overrides):
    data = dict(
        name="double-integrator",
        state=X,
        control=U,
        dynamics=ca.vertcat(X[1], U),
        running_cost=U**2,
        initial_state=[1.0, 0.0],
        final_time=FixedTime(2.0),
    )
    data.update(overrides)
    return OptimalControlProblem(**data)


def _check(build, field, fragment=""):
    with pytest.raises(ProblemDefinitionError) as err:
        build()
    assert err.value.field == field, str(err.value)
    assert re.search(fragment, str(err.value)), str(err.value)
    assert str(err.value).startswith(f"{field}: expected ")


MX_T = ca.MX.sym("t")
CASES = {
    # blamed on the wrong field before
    "parameters=2*p": (dict(parameters=2 * P, parameter_values=[1.0]), "parameters", "pure"),
    "control=x": (dict(control=X[0]), "control", "distinct from the state"),
    "control=x (whole)": (dict(control=X, dynamics=X), "control", "distinct from the state"),
    "MX time, SX state": (dict(time=MX_T), "time", "SX"),
    "duplicated state symbol": (
        dict(state=ca.vertcat(X[0], X[0]), dynamics=ca.vertcat(U, U)),
        "state",
        "distinct",
    ),
    "time=x[0]": (dict(time=X[0]), "time", "distinct from the state"),
    "parameters share the control": (dict(parameters=U, parameter_values=[0.0]), "parameters", ""),
    # raw exceptions before
    "dynamics=None": (dict(dynamics=None), "dynamics", "expression"),
    "running_cost='u^2'": (dict(running_cost="u^2"), "running_cost", "expression"),
    "path_constraints='x<=1'": (dict(path_constraints="x<=1"), "path_constraints", "expression"),
    "state_names=5": (dict(state_names=5), "state_names", "strings"),
    "state_names='ab'": (dict(state_names="ab"), "state_names", "strings"),
    "empty control": (dict(control=ca.SX(0, 1), dynamics=X), "control", "at least 1"),
    "MX dynamics, SX state": (dict(dynamics=ca.MX.sym("f", 2)), "dynamics", "SX"),
    # accepted before
    "control_lower=[inf]": (dict(control_lower=[np.inf]), "control_lower", r"\+inf"),
    "control_upper=[-inf]": (dict(control_upper=[-np.inf]), "control_upper", "-inf"),
    "NaN in dynamics": (dict(dynamics=ca.vertcat(X[1], np.nan * U)), "dynamics", "nan"),
    "inf in dynamics": (dict(dynamics=ca.vertcat(X[1] + np.inf, U)), "dynamics", "inf"),
    "NaN in running cost": (dict(running_cost=U**2 + np.nan), "running_cost", "nan"),
    "inf terminal cost": (dict(terminal_cost=np.inf * X[0]), "terminal_cost", "inf"),
    "NaN constant cost": (dict(running_cost=float("nan")), "running_cost", "finite"),
    "complex x0": (dict(initial_state=[1.0 + 2j, 0.0]), "initial_state", "real"),
    "bool in x0": (dict(initial_state=[True, 0.0]), "initial_state", "real"),
    "str x0": (dict(initial_state=["1", "0"]), "initial_state", "real"),
    "bool running cost": (dict(running_cost=True), "running_cost", ""),
    "complex running cost": (dict(running_cost=1j), "running_cost", ""),
    "bool control bound": (dict(control_lower=[False]), "control_lower", "real"),
    "TargetState(indices=(0.7,))": (
        dict(terminal=None),
        None,
        None,
    ),  # (constructed below: the error comes from TargetState itself)
}


@pytest.mark.parametrize("case", [c for c in CASES if CASES[c][1] is not None])
def test_issue_examples_name_the_right_field(case):
    overrides, field, fragment = CASES[case]
    _check(lambda: _problem(**overrides), field, fragment)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(indices=(0.7,), values=(0.0,)), "terminal.indices"),
        (dict(indices=0, values=(0.0,)), "terminal.indices"),
        (dict(indices=(True,), values=(0.0,)), "terminal.indices"),
        (dict(indices=(0,), values=("0",)), "terminal.values"),
        (dict(indices=(0,), values=(np.nan,)), "terminal.values"),
        (dict(indices=(0, 1), values=(0.0,)), "terminal.values"),
        (dict(indices=(), values=()), "terminal.indices"),
    ],
)
def test_target_state_is_strict(kwargs, field):
    _check(lambda: TargetState(**kwargs), field)


def test_manifold_names_must_match_its_rows():
    _check(
        lambda: TerminalManifold(expression=ca.vertcat(X[0], X[1]), names=("only-one",)),
        "terminal.names",
        "2 labels",
    )
    _check(lambda: TerminalManifold(expression="x0 = 0"), "terminal.expression")
    _check(
        lambda: _problem(terminal=TerminalManifold(expression=X[0] + ca.SX.sym("q"))),
        "terminal.expression",
        "unknown symbols",
    )


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: FixedTime(True), "final_time.tf"),
        (lambda: FixedTime("70"), "final_time.tf"),
        (lambda: FixedTime(1j), "final_time.tf"),
        (lambda: FreeTime(guess=True, bounds=(0.5, 2.0)), "final_time.guess"),
        (lambda: FreeTime(guess=1.0, bounds=("0.5", 2.0)), "final_time.bounds"),
        (lambda: FreeTime(guess=1.0, bounds=(0.5, 2.0, 3.0)), "final_time.bounds"),
    ],
)
def test_final_times_refuse_bools_and_strings(build, field):
    _check(build, field)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(wet_mass=True), "wet_mass"),
        (dict(wet_mass="2000"), "wet_mass"),
        (dict(dry_mass=None), "dry_mass"),
        (dict(alpha=1j), "alpha"),
        (dict(gravity=(True, 0.0, 0.0)), "gravity"),
        (dict(thrust_max=np.inf), "thrust_max"),
    ],
)
def test_vehicle_parameters_name_the_right_field(kwargs, field):
    _check(lambda: PointMassParameters(**kwargs), field)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(glide_slope_deg=True), "glide_slope_deg"),
        (dict(final_time=True), "final_time"),
        (dict(final_time="70"), "final_time"),
        (dict(intervals=50.0), "intervals"),
        (dict(intervals=True), "intervals"),
        (dict(initial_position=[1.0 + 1j, 0, 0]), "initial_position"),
        (dict(objective=3), "objective"),
        (dict(name=3), "name"),
        (dict(tf_bracket=(True, 50.0)), "tf_bracket"),
        (dict(max_speed="90"), "max_speed"),
    ],
)
def test_powered_descent_fields_are_strict(kwargs, field):
    _check(lambda: PoweredDescentProblem(**kwargs), field)


def test_valid_variants_are_still_accepted():
    # ints are real numbers; numpy scalars too; a DM constant dynamics; infinite box sides.
    p = _problem(
        initial_state=np.array([1, 0]),
        control_lower=[-np.inf],
        control_upper=[np.float64(2.0)],
        final_time=FixedTime(np.int64(2)),
        terminal=TargetState(indices=(np.int64(0),), values=(0,)),
    )
    assert p.final_time.tf == 2.0 and p.terminal.indices == (0,)
    mx_x, mx_u = ca.MX.sym("x", 2), ca.MX.sym("u")
    q = OptimalControlProblem(
        name="mx",
        state=mx_x,
        control=mx_u,
        dynamics=ca.vertcat(mx_x[1], mx_u),
        running_cost=mx_u**2,
        initial_state=[1.0, 0.0],
        final_time=FixedTime(1.0),
    )
    assert q.n_x == 2


def test_errors_cross_process_boundaries_intact():
    """A worker process (`lander crosscheck --jobs`) sends its exception back pickled: the same
    type, fields and message, also when the received value itself cannot be pickled."""
    import pickle

    from ocp.errors import ProblemDefinitionError, SolverError

    errors = [
        ProblemDefinitionError("problem", "one of a, b", "c"),
        ProblemDefinitionError("dynamics", "a CasADi expression", lambda x: x),
    ]
    for err in errors:
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is ProblemDefinitionError and str(back) == str(err)
        assert (back.field, back.expected) == (err.field, err.expected)
    err = SolverError("ipopt", "Invalid_Option", "nlpsol could not be created")
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is SolverError and str(back) == str(err) and back.backend == "ipopt"
