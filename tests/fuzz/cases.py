"""Generators of malformed problems, options and TOML configs, and the outcome classifier.

Each generated case is ``(build, field)``: calling ``build()`` must raise a
`ProblemDefinitionError` whose ``field`` is ``field`` and whose message starts with it.
`classify` runs a case and returns one of `OUTCOMES`:

- ``"rejected"``: the right error, naming the right field (the only good outcome);
- ``"misnamed"``: a `ProblemDefinitionError` naming another field;
- ``"crash"``: any other exception (raw CasADi/numpy/TypeError ...);
- ``"hang"``: no answer within `CASE_BUDGET` seconds;
- ``"accepted"``: no error at all, although the input is malformed.

Every malformed value comes from a family (wrong type, bool or string for a number, complex,
NaN/inf, wrong size, wrong sign, wrong symbol kind, impure/duplicated/overlapping symbols,
unknown symbols, non-finite constants, inconsistent data); sizes, names and magnitudes are
drawn by hypothesis so that thousands of distinct cases exist.
"""

from __future__ import annotations

import signal
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np
from hypothesis import strategies as st

from ocp import (
    FixedTime,
    FreeTime,
    OptimalControlProblem,
    ProblemDefinitionError,
    TargetState,
    TerminalManifold,
)

OUTCOMES = ("rejected", "misnamed", "crash", "hang", "accepted")
CASE_BUDGET = 20.0  # [s] far above any construction (milliseconds); a hang, not a slow case


class _Hang(BaseException):
    pass


def _alarm(signum, frame):
    raise _Hang


def classify(build, field: str) -> tuple[str, str]:
    """Run ``build()`` and return ``(outcome, detail)``."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_BUDGET)
    try:
        build()
    except _Hang:
        return "hang", f"no answer within {CASE_BUDGET} s"
    except ProblemDefinitionError as err:
        ok = err.field == field and str(err).startswith(f"{field}: expected ")
        return ("rejected" if ok else "misnamed"), str(err)
    except Exception as err:  # noqa: BLE001 - that is the point: any other exception
        return "crash", f"{type(err).__name__}: {err}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return "accepted", ""


# -- bad scalars and vectors -----------------------------------------------------------------
def bad_number(draw, *, positive: bool = False, allow_none: bool = False):
    """A value that is not a finite real number (or, with ``positive``, one <= 0)."""
    options = ["bool", "str", "complex", "nan", "inf", "list", "dict", "object"]
    if not allow_none:
        options.append("none")
    if positive:
        options += ["zero", "negative"]
    kind = draw(st.sampled_from(options))
    x = draw(st.floats(0.001, 1e4))
    return {
        "bool": draw(st.booleans()),
        "str": draw(st.sampled_from([f"{x}", "abc", "", "1e3"])),
        "complex": complex(x, draw(st.floats(0.1, 10.0))),
        "nan": float("nan"),
        "inf": draw(st.sampled_from([np.inf, -np.inf])),
        "list": [x, x],
        "dict": {"value": x},
        "object": object(),
        "none": None,
        "zero": 0.0,
        "negative": -x,
    }[kind]


def bad_vector(draw, n: int, *, allow_inf: bool = False, allow_none: bool = False):
    """A value that is not ``n`` finite real numbers (``allow_*``: inf / None are valid)."""
    good = [draw(st.floats(-100.0, 100.0)) for _ in range(n)]
    kinds = ["size", "nan", "inf", "bool", "str", "complex", "text"]
    kind = draw(st.sampled_from(kinds + ([] if allow_none else ["none"])))
    if kind == "inf" and allow_inf:
        kind = "nan"
    k = draw(st.integers(0, n - 1))
    bad = list(good)
    if kind == "size":
        m = draw(st.integers(0, n + 4).filter(lambda m: m != n))
        return [1.0] * m
    if kind == "none":
        return None
    if kind == "text":
        return "1, 2, 3"
    bad[k] = {
        "nan": float("nan"),
        "inf": float("inf"),
        "bool": True,
        "str": "1.0",
        "complex": 1.0 + 2.0j,
    }[kind]
    return bad


# -- optimal control problems ----------------------------------------------------------------
@st.composite
def ocp_cases(draw):
    kind = draw(st.sampled_from([ca.SX, ca.MX]))
    other = ca.MX if kind is ca.SX else ca.SX
    n_x, n_u = draw(st.integers(1, 4)), draw(st.integers(1, 3))
    x, u = kind.sym("x", n_x), kind.sym("u", n_u)
    f = ca.vertcat(*[u[i % n_u] + 0.5 * x[i] for i in range(n_x)])
    base = dict(
        name=draw(st.text(min_size=1, max_size=8)),
        state=x,
        control=u,
        dynamics=f,
        running_cost=ca.sumsqr(u) + ca.sumsqr(x),
        initial_state=[draw(st.floats(-10, 10)) for _ in range(n_x)],
        final_time=FixedTime(draw(st.floats(0.1, 10.0))),
    )
    field = draw(st.sampled_from(sorted(_OCP_BAD)))
    overrides, expected = _OCP_BAD[field](draw, kind, other, x, u, n_x, n_u)
    data = {**base, **overrides}
    return (lambda: OptimalControlProblem(**data)), expected, f"OCP.{field}"


def _state(draw, kind, other, x, u, n_x, n_u):
    choice = draw(st.sampled_from(["expr", "dup", "kind", "str", "none", "empty", "matrix"]))
    if choice == "dup" and kind is ca.MX:
        choice = "expr"
    value = {
        "expr": lambda: 2 * x,
        "dup": lambda: ca.vertcat(x[0], x[0]),
        "kind": lambda: other.sym("x", n_x),
        "str": lambda: "x",
        "none": lambda: None,
        "empty": lambda: kind(0, 1),
        "matrix": lambda: kind.sym("x", n_x, 2),
    }[choice]()
    return {"state": value}, "state"


def _control(draw, kind, other, x, u, n_x, n_u):
    choice = draw(st.sampled_from(["overlap", "expr", "kind", "empty", "str", "none", "dup"]))
    if choice == "dup" and kind is ca.MX:
        choice = "overlap"
    value = {
        "overlap": lambda: x if kind is ca.MX else x[draw(st.integers(0, n_x - 1))],
        "expr": lambda: 3 * u,
        "kind": lambda: other.sym("u", n_u),
        "empty": lambda: kind(0, 1),
        "str": lambda: "u",
        "none": lambda: None,
        "dup": lambda: ca.vertcat(u[0], u[0]),
    }[choice]()
    return {"control": value}, "control"


def _time(draw, kind, other, x, u, n_x, n_u):
    choice = draw(st.sampled_from(["kind", "vector", "expr", "str", "state", "control"]))
    value = {
        "kind": lambda: other.sym("t"),
        "vector": lambda: kind.sym("t", 2),
        "expr": lambda: 2 * kind.sym("t"),
        "str": lambda: "t",
        "state": lambda: x if kind is ca.MX and n_x == 1 else x[0],
        "control": lambda: u if kind is ca.MX and n_u == 1 else u[0],
    }[choice]()
    return {"time": value}, "time"


def _parameters(draw, kind, other, x, u, n_x, n_u):
    n_p = draw(st.integers(1, 3))
    p = kind.sym("p", n_p)
    choice = draw(st.sampled_from(["expr", "kind", "state", "str", "values"]))
    if choice == "values":
        return {"parameters": p, "parameter_values": bad_vector(draw, n_p)}, "parameter_values"
    value = {
        "expr": lambda: 2 * p,
        "kind": lambda: other.sym("p", n_p),
        "state": lambda: x,
        "str": lambda: "p",
    }[choice]()
    return {"parameters": value, "parameter_values": [1.0] * n_p}, "parameters"


def _bad_expression(draw, kind, other, x, u, n_rows, *, allow_u=True, optional=False):
    sym = kind.sym("w")
    base = ca.vertcat(*[x[0] + (u[0] if allow_u else 0) for _ in range(n_rows)])
    choices = ["str", "nan", "inf", "unknown", "kind", "bool", "complex", "shape", "dict",
               "nan-number"] + ([] if optional else ["none"])  # fmt: skip
    choice = draw(st.sampled_from(choices))
    return {
        "none": lambda: None,
        "str": lambda: "u^2",
        "nan": lambda: base * np.nan,
        "inf": lambda: base + np.inf,
        "unknown": lambda: base + sym,
        "kind": lambda: other.sym("e", n_rows),
        "bool": lambda: True,
        "complex": lambda: 1j,
        "shape": lambda: ca.repmat(x[0], n_rows + 1, 2),
        "dict": lambda: {"f": 1},
        "nan-number": lambda: float("nan"),
    }[choice]()


def _dynamics(draw, kind, other, x, u, n_x, n_u):
    return {"dynamics": _bad_expression(draw, kind, other, x, u, n_x)}, "dynamics"


def _running_cost(draw, kind, other, x, u, n_x, n_u):
    return {"running_cost": _bad_expression(draw, kind, other, x, u, 1)}, "running_cost"


def _terminal_cost(draw, kind, other, x, u, n_x, n_u):
    if draw(st.booleans()):
        return {"terminal_cost": x[0] * u[0]}, "terminal_cost"  # depends on the control
    value = _bad_expression(draw, kind, other, x, u, 1, allow_u=False)
    return {"terminal_cost": value}, "terminal_cost"


def _path_constraints(draw, kind, other, x, u, n_x, n_u):
    n_g = draw(st.integers(1, 3))
    # None is valid here (no path constraints); "shape" is a matrix, not a column.
    value = _bad_expression(draw, kind, other, x, u, n_g, optional=True)
    return {"path_constraints": value}, "path_constraints"


def _path_names(draw, kind, other, x, u, n_x, n_u):
    g = ca.vertcat(x[0] - 1, u[0] - 2)
    names = draw(st.sampled_from([("only",), ("a", "b", "c"), (1, 2), "ab", 5]))
    return {"path_constraints": g, "path_constraint_names": names}, "path_constraint_names"


def _initial_state(draw, kind, other, x, u, n_x, n_u):
    return {"initial_state": bad_vector(draw, n_x)}, "initial_state"


def _final_time(draw, kind, other, x, u, n_x, n_u):
    value = draw(st.sampled_from([3.0, None, "70", (0.0, 1.0), True, FreeTime]))
    return {"final_time": value}, "final_time"


def _bounds(draw, kind, other, x, u, n_x, n_u):
    choice = draw(st.sampled_from(["lower-inf", "upper-inf", "crossed", "lower", "upper"]))
    if choice == "lower-inf":
        return {"control_lower": [np.inf] * n_u}, "control_lower"
    if choice == "upper-inf":
        return {"control_upper": [-np.inf] * n_u}, "control_upper"
    if choice == "crossed":
        lo = draw(st.floats(0.1, 10.0))
        return {"control_lower": [lo] * n_u, "control_upper": [-lo] * n_u}, "control_lower"
    key = f"control_{choice}"
    return {key: bad_vector(draw, n_u, allow_inf=True, allow_none=True)}, key


def _terminal(draw, kind, other, x, u, n_x, n_u):
    choice = draw(st.sampled_from(["type", "index", "control", "unknown", "kind"]))
    if choice == "type":
        return {"terminal": draw(st.sampled_from(["land", 3, (0, 1.0)]))}, "terminal"
    if choice == "index":
        i = draw(st.integers(n_x, n_x + 5))
        return {"terminal": TargetState(indices=(i,), values=(0.0,))}, "terminal.indices"
    h = {
        "control": lambda: x[0] + u[0],
        "unknown": lambda: x[0] + kind.sym("q"),
        "kind": lambda: other.sym("h"),
    }[choice]()
    return {"terminal": TerminalManifold(expression=h)}, "terminal.expression"


def _labels(draw, kind, other, x, u, n_x, n_u):
    key = draw(st.sampled_from(["state_names", "state_units", "control_names", "control_units"]))
    n = n_x if key.startswith("state") else n_u
    value = draw(st.sampled_from([5, "ab", tuple("a" * (n + 1)), (1,) * n, 2.5, ["x"] * (n + 2)]))
    return {key: value}, key


def _meta(draw, kind, other, x, u, n_x, n_u):
    key = draw(st.sampled_from(["name", "description", "meta"]))
    value = {"name": 3, "description": 5.0, "meta": [1, 2]}[key]
    if key == "name" and draw(st.booleans()):
        value = None
    return {key: value}, key


_OCP_BAD = {
    "state": _state,
    "control": _control,
    "time": _time,
    "parameters": _parameters,
    "dynamics": _dynamics,
    "running_cost": _running_cost,
    "terminal_cost": _terminal_cost,
    "path_constraints": _path_constraints,
    "path_constraint_names": _path_names,
    "initial_state": _initial_state,
    "final_time": _final_time,
    "bounds": _bounds,
    "terminal": _terminal,
    "labels": _labels,
    "meta": _meta,
}


# -- the small problem types -----------------------------------------------------------------
@st.composite
def time_and_target_cases(draw):
    which = draw(st.sampled_from(["FixedTime", "FreeTime.guess", "FreeTime.bounds",
                                  "FreeTime.outside", "TargetState.indices",
                                  "TargetState.values", "TerminalManifold.names",
                                  "TerminalManifold.expression"]))  # fmt: skip
    if which == "FixedTime":
        v = bad_number(draw, positive=True)
        return (lambda: FixedTime(v)), "final_time.tf", which
    if which == "FreeTime.guess":
        v = bad_number(draw)
        return (lambda: FreeTime(guess=v, bounds=(0.5, 5.0))), "final_time.guess", which
    if which == "FreeTime.bounds":
        b = draw(st.sampled_from([None, (1.0,), (2.0, 1.0), (-1.0, 2.0), "0,1", (True, 2.0)]))
        if draw(st.booleans()):
            b = (bad_number(draw), 5.0)
        return (lambda: FreeTime(guess=1.0, bounds=b)), "final_time.bounds", which
    if which == "FreeTime.outside":
        lo = draw(st.floats(0.1, 5.0))
        g = draw(st.sampled_from([lo / 2, lo * 20]))
        return (lambda: FreeTime(guess=g, bounds=(lo, lo * 10))), "final_time.guess", which
    if which == "TargetState.indices":
        idx = draw(st.sampled_from([0, (0.7,), (True,), ("0",), (), (-1,), (1, 1), None]))
        f = "terminal.indices"
        return (lambda: TargetState(indices=idx, values=(0.0,) * max(1, _len(idx)))), f, which
    if which == "TargetState.values":
        n = draw(st.integers(1, 4))
        vals = bad_vector(draw, n)
        return (lambda: TargetState(indices=tuple(range(n)), values=vals)), "terminal.values", which
    x = ca.SX.sym("x", 3)
    if which == "TerminalManifold.names":
        names = draw(st.sampled_from([("a",), ("a", "b", "c"), (1, 2), "ab", 7]))
        h = ca.vertcat(x[0], x[1])
        return (lambda: TerminalManifold(expression=h, names=names)), "terminal.names", which
    e = draw(st.sampled_from(["x0 = 0", None, 3.0, ca.SX(0, 1), ca.SX.sym("h", 2, 2)]))
    return (lambda: TerminalManifold(expression=e)), "terminal.expression", which


def _len(v) -> int:
    try:
        return len(v)
    except TypeError:
        return 1


# -- vehicle, landing problem and solver options -------------------------------------------


@st.composite
def model_and_option_cases(draw):
    from guidance.convex import ClarabelOptions
    from guidance.direct import IpoptOptions
    from indirect import (
        Collocation,
        CollocationOptions,
        IndirectMultipleShooting,
        ShootingOptions,
    )
    from ocp.landing import PoweredDescentProblem
    from ocp.models.point_mass import PointMassParameters

    table = {
        "PointMassParameters": (PointMassParameters, "", {
            "wet_mass": "pos", "dry_mass": "pos", "alpha": "num", "thrust_min": "pos",
            "thrust_max": "pos", "gravity": 3, "planet_rate": 3}),
        "PoweredDescentProblem": (PoweredDescentProblem, "", {
            "glide_slope_deg": "opt", "pointing_deg": "opt", "max_speed": "opt",
            "final_time": "opt", "intervals": "int2", "initial_position": 3,
            "initial_velocity": 3, "target": 3, "objective": "str", "name": "text",
            "tf_bracket": "pair"}),
        "ShootingOptions": (ShootingOptions, "options.", {
            "tolerance": "pos", "rtol": "pos", "atol": "pos", "costate_scale": "pos",
            "path_tolerance": "pos", "smoothing": "num", "max_iterations": "int1",
            "max_switches": "int0", "samples": "int2", "stall_iterations": "int0",
            "integrator": "str", "time_limit": "opt", "homotopy": "seq"}),
        "Collocation": (Collocation, "Collocation.", {"nodes": "int2"}),
        "CollocationOptions": (CollocationOptions, "options.", {
            "tol": "pos", "bc_tol": "opt", "max_nodes": "int1",
            "constraint_tol": "num", "evaluator": "str", "verbose": "enum",
            "time_limit": "opt", "smoothing": "seq"}),
        "IpoptOptions": (IpoptOptions, "options.", {
            "tol": "pos", "acceptable_tol": "pos", "max_iter": "int0", "mu_strategy": "str",
            "print_level": "enum", "time_limit": "opt", "fallback": "flag", "extra": "dict"}),
        "ClarabelOptions": (ClarabelOptions, "options.", {
            "tol_gap_abs": "pos", "tol_gap_rel": "pos", "tol_feas": "pos", "max_iter": "int1",
            "time_limit": "opt"}),
        "IndirectMultipleShooting": (IndirectMultipleShooting, "", {"segments": "int2"}),
    }  # fmt: skip
    cls_name = draw(st.sampled_from(sorted(table)))
    cls, prefix, spec = table[cls_name]
    key = draw(st.sampled_from(sorted(spec)))
    value = _bad_for(draw, spec[key])
    field = prefix + key
    return (lambda: cls(**{key: value})), field, f"{cls_name}.{key}"


def _bad_for(draw, kind):
    if isinstance(kind, int):
        return bad_vector(draw, kind)
    if kind in ("pos", "num"):
        return bad_number(draw, positive=(kind == "pos"))
    if kind == "opt":  # None allowed, so never None here
        return bad_number(draw, positive=True, allow_none=True)
    if kind.startswith("int"):
        low = int(kind[3:])
        return draw(
            st.sampled_from(
                [True, 2.5, float(low + 3), "3", None, low - 1 - draw(st.integers(0, 9)), 1j, [3]]
            )  # fmt: skip
        )
    if kind in ("str", "text"):
        return draw(
            st.sampled_from([3, None, ["a"], True] + (["bogus-name"] if kind == "str" else []))
        )
    if kind == "enum":
        return draw(st.sampled_from([True, -1, 13, 99, "1", 1.5, None]))
    if kind == "flag":
        return draw(st.sampled_from([1, 0, "yes", None, 1.0]))
    if kind == "dict":
        return draw(st.sampled_from([[("a", 1)], "tol=1", 3, {1: "x"}]))
    if kind == "pair":
        return draw(st.sampled_from([(5.0, 1.0), (True, 5.0), ("1", "5"), (1.0,), 3.0,
                                     (-1.0, 5.0), (1.0, np.inf)]))  # fmt: skip
    if kind == "seq":
        return draw(st.sampled_from(["abc", (True,), (1.0, "a"), (-1.0,), (np.nan,), 1j, None]))
    if kind == "obj":
        return draw(st.sampled_from([None, {}, "default", 3]))
    raise AssertionError(kind)


# -- TOML configurations of `lander land` ------------------------------------------------------
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float) and np.isnan(v):
        return "nan"
    if isinstance(v, float) and np.isinf(v):
        return "inf" if v > 0 else "-inf"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(e) for e in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(e)}" for k, e in v.items()) + "}"
    return repr(v)


_TOML_TOP = {
    "initial_position": 3, "initial_velocity": 3, "target": 3, "glide_slope_deg": "deg90",
    "pointing_deg": "deg180", "max_speed": "pos", "final_time": "pos", "tf_bracket": "pair",
    "intervals": "int2", "objective": "str", "name": "text",
}  # fmt: skip
_TOML_VEHICLE = {
    "gravity": 3, "planet_rate": 3, "wet_mass": "pos", "dry_mass": "pos", "alpha": "num",
    "thrust_min": "pos", "thrust_max": "pos",
}  # fmt: skip


def _toml_bad(draw, kind):
    """A TOML-expressible bad value (no None, no complex, no Python objects)."""
    if isinstance(kind, int):
        return draw(st.sampled_from([[1.0] * (kind - 1), [1.0] * (kind + 1), ["1", 2.0, 3.0],
                                     [True, 1.0, 2.0], [float("nan"), 0.0, 0.0], "1,2,3", 3.0,
                                     [float("inf"), 0.0, 0.0]]))  # fmt: skip
    x = draw(st.floats(0.001, 1e4))
    if kind in ("pos", "num", "deg90", "deg180"):
        choices = [True, f"{x:.3f}", float("nan"), float("inf"), [x], {"v": x}]
        if kind != "num":
            choices += [-x, 0.0]
        if kind == "deg90":
            choices += [90.0 + x]
        if kind == "deg180":
            choices += [180.0 + x]
        return draw(st.sampled_from(choices))
    if kind == "int2":
        return draw(st.sampled_from([1, 0, -5, 20.5, "20", True, 10**12, [20]]))
    if kind in ("str", "text"):
        return draw(
            st.sampled_from([3, True, ["min-fuel"]] + (["fastest"] if kind == "str" else []))
        )
    if kind == "pair":
        return draw(st.sampled_from([[5.0, 1.0], [True, 50.0], ["1", "5"], [1.0], 3.0,
                                     [-1.0, 5.0], [1.0, float("inf")]]))  # fmt: skip
    raise AssertionError(kind)


@st.composite
def toml_cases(draw):
    """A TOML file for `lander land --config`, malformed in one place."""
    from lander.cli import land

    kind = draw(st.sampled_from(["top", "vehicle", "unknown", "empty", "syntax", "binary",
                                 "vehicle-type", "consistency"]))  # fmt: skip
    good = {"intervals": draw(st.integers(5, 40))}
    if kind == "top":
        key = draw(st.sampled_from(sorted(_TOML_TOP)))
        text, field = _dump({**good, key: _toml_bad(draw, _TOML_TOP[key])}), key
    elif kind == "vehicle":
        key = draw(st.sampled_from(sorted(_TOML_VEHICLE)))
        bad = _toml_value(_toml_bad(draw, _TOML_VEHICLE[key]))
        text, field = _dump(good) + f"[vehicle]\n{key} = {bad}\n", key
    elif kind == "unknown":
        names = st.from_regex(r"[a-z][a-z_]{2,12}", fullmatch=True)
        key = draw(
            names.filter(lambda k: k not in _TOML_TOP and k not in ("vehicle", "description"))
        )
        text, field = _dump({**good, key: 1.0}), "config"
    elif kind == "empty":
        text, field = draw(st.sampled_from(["", "\n", "# only a comment\n"])), "--config"
    elif kind == "syntax":
        text = draw(st.sampled_from(["intervals = = 3\n", "[vehicle\n", 'x = "\n']))
        field = "--config"
    elif kind == "binary":
        text = bytes(draw(st.lists(st.integers(128, 255), min_size=4, max_size=64)))
        field = "--config"
    elif kind == "vehicle-type":
        bad = draw(st.sampled_from(["3", "[1, 2]", "true"]))
        text, field = _dump(good) + f"vehicle = {bad}\n", "config.vehicle"
    else:  # dry mass at or above the wet mass
        wet = draw(st.floats(100.0, 3000.0))
        dry = wet * draw(st.floats(1.0, 3.0))
        text = _dump(good) + f"[vehicle]\nwet_mass = {wet!r}\ndry_mass = {dry!r}\n"
        field = "dry_mass"

    def build():
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "case.toml"
            path.write_bytes(text if isinstance(text, bytes) else text.encode())
            land.problem_from_config("min-fuel", str(path))

    return build, field, f"toml.{kind}"


def _dump(body: dict) -> str:
    return "".join(f"{k} = {_toml_value(v)}\n" for k, v in body.items())
