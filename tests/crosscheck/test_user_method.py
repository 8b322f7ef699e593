"""The extension point is open: a transcription of the user's own (`tests.user_euler`, explicit
Euler, written with public names only) goes through `solve_direct`, `certify`,
`crosscheck_ocp` and ``lander solve`` like a built-in one (issue 22)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from crosscheck import certify, crosscheck_ocp
from crosscheck.methods import Transcription, method_of
from crosscheck.registry import METHODS, Role, register
from crosscheck.verdict import Verdict
from guidance.direct import solve_direct
from indirect import solve_riccati
from ocp import FixedTime, OptimalControlProblem
from ocp.errors import ProblemDefinitionError
from tests.user_euler import ExplicitEuler

ROOT = Path(__file__).resolve().parents[2]


def _scalar_lq() -> OptimalControlProblem:
    # the README's problem: min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2, dx/dt = 0.7 x + 1.3 u
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return OptimalControlProblem(name="scalar-lq", state=x, control=u,
                                 dynamics=0.7 * x + 1.3 * u,
                                 running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
                                 initial_state=[1.5], final_time=FixedTime(2.0))  # fmt: skip


@pytest.fixture
def euler():
    method = register(ExplicitEuler)
    yield method
    METHODS.unregister(method.name)


def test_the_cost_converges_to_the_riccati_optimum_at_first_order():
    problem = _scalar_lq()
    # Source: closed form, V(0, x0) = S(0) x0^2 from the scalar Riccati equation
    exact = solve_riccati(problem).raise_if_failed().predicted_cost
    errors = [abs(solve_direct(problem, ExplicitEuler(intervals=n)).cost - exact)
              for n in (200, 400)]  # fmt: skip
    order = np.log2(errors[0] / errors[1])
    assert abs(order - ExplicitEuler.order) < 0.1, order  # the declared order, measured


def test_a_users_transcription_is_certified_by_its_own_costate_map(euler):
    problem = _scalar_lq()
    res = solve_direct(problem, ExplicitEuler(intervals=800))
    assert res.success, res.message
    assert method_of(res) is euler  # the registered method owns its results
    cert = certify(problem, res)
    assert cert.verdict is Verdict.PASS, [c.as_dict() for c in cert.checks if not c.passed]
    # its tolerances are measured on its own N/2 solve, as a built-in transcription's are
    assert "N/2 = 400 intervals" in cert.check("costate_equation").tolerance_source
    # a costate 5 % off fails: the certificate can tell
    rec = euler.costate(problem, res)
    bad = replace(rec, trajectory=replace(rec.trajectory, costate=1.05 * rec.trajectory.costate))
    assert certify(problem, bad).verdict is Verdict.FAIL


def test_an_unregistered_transcription_is_still_certified():
    """Every transcription's map is its own ``costate_map``: registration names a method for
    the registry's callers, it is not needed to certify a result."""
    problem = _scalar_lq()
    res = solve_direct(problem, ExplicitEuler(intervals=800))
    owner = method_of(res)
    assert isinstance(owner, Transcription) and owner.method_class is ExplicitEuler
    assert certify(problem, res).verdict is Verdict.PASS


def test_crosscheck_ocp_runs_a_registered_method_against_riccati(euler):
    report = crosscheck_ocp(_scalar_lq(), "lq", methods=(euler.name,), intervals=800)
    assert set(report.methods) == {"riccati", "explicit-euler"}
    assert report.verdict is Verdict.PASS, [c.as_dict() for c in report.checks if not c.passed]
    assert {c.name for c in report.checks if c.method == euler.name} >= {
        "cost_gap",
        "costate_error",
    }


def test_the_registry_refuses_what_is_not_a_method_and_names_it():
    with pytest.raises(ProblemDefinitionError, match="method"):
        register(object())
    with pytest.raises(ProblemDefinitionError, match="method.name"):
        register(Transcription(type(METHODS["radau"].transcription(10))))  # "radau" is taken
    with pytest.raises(ProblemDefinitionError, match="no-such-method"):
        METHODS["no-such-method"]
    assert METHODS["radau"].role is Role.DIRECT and METHODS["shooting"].role is Role.INDIRECT
    assert "lcvx" not in METHODS.crosscheckable()  # LCVX is certified by crosscheck_landing


def test_an_installed_plugin_reaches_lander_solve(tmp_path):
    """An installed package names its method in the ``lander_guidance.methods`` entry points;
    ``lander solve --method`` then offers and runs it (here a fake distribution on the path)."""
    dist = tmp_path / "lander_user_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: lander-user-plugin\nVersion: 0.1\n"
    )
    (dist / "entry_points.txt").write_text(
        "[lander_guidance.methods]\nexplicit-euler = tests.user_euler:ExplicitEuler\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}

    def solve(method: str) -> dict:
        out = subprocess.run(
            [sys.executable, "-m", "lander.cli", "solve", "regulate-hover", "--method", method,
             "--intervals", "400", "--json"],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout.strip().splitlines()[-1])

    euler, riccati = solve("explicit-euler"), solve("riccati")
    assert euler["method"] == "explicit-euler" and euler["status"] == "SOLVED"
    # first order on 400 intervals: within a few per cent of the exact LQ optimum
    assert abs(euler["cost"] - riccati["cost"]) / riccati["cost"] < 0.05
