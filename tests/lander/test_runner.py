"""The crosscheck itself: every seed problem passes, indirect solves start from the duals."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from crosscheck.certificate import CEILING, Verdict
from guidance.direct import HermiteSimpson, solve_direct
from lander.runner import crosscheck_problem

SEED = ["regulate-hover", "regulate-descent", "track", "ascent", "mission-flat",
        "mission-platform", "nonlinear-hover"]  # fmt: skip


@pytest.fixture(scope="module")
def reports():
    return {name: crosscheck_problem(name) for name in SEED}


@pytest.mark.parametrize("name", SEED)
def test_every_seed_problem_passes_with_both_default_direct_methods(reports, name):
    rep = reports[name]
    assert set(rep.methods) >= {"hermite-simpson", "radau"}
    failed = [c.as_dict() for c in rep.checks if not c.passed]
    assert rep.passed, failed
    kinds = {c.name.split(".")[-1] for c in rep.checks}
    assert {"cost_gap", "costate_error", "costate_equation", "transversality"} <= kinds


@pytest.mark.parametrize(("name", "indirect"), [
    ("nonlinear-hover", "collocation"), ("ascent", "shooting"),
    ("mission-flat", "shooting"), ("mission-platform", "shooting"),
])  # fmt: skip
def test_indirect_solve_started_only_from_the_duals_converges(reports, name, indirect):
    """No hand-set costate: the start is the costate recovered from the NLP multipliers."""
    rep = reports[name]
    for _, _, runs in rep.phases:
        run = runs[indirect]
        assert run.success, run.status
        if indirect == "shooting":
            assert run.result.starts_tried == 1  # a single start, from the duals
    # Source: seed report, Section VI (t1 = 2.16 s; mission time 8.097 s on M1). On M2 the
    # crosscheck's direct and indirect solutions agree with each other on a cheaper extremal
    # than the report's 7.315 s one (see the Part III study), so no report value is asserted.
    expected_tf = {"ascent": 2.16, "mission-flat": 8.097}
    if name in expected_tf:
        np.testing.assert_allclose(rep.methods[indirect].final_time, expected_tf[name],
                                   rtol=2e-3)  # fmt: skip


def test_direct_from_indirect_warm_start_needs_fewer_iterations(reports):
    """The other direction: an indirect solution is a good start for the NLP."""
    _, problem, runs = reports["nonlinear-hover"].phases[0]
    cold = solve_direct(problem, HermiteSimpson(100))
    warm = solve_direct(problem, HermiteSimpson(100), guess=runs["collocation"].trajectory)
    assert cold.success and warm.success
    assert warm.stats.iterations < cold.stats.iterations
    np.testing.assert_allclose(warm.cost, cold.cost, rtol=1e-9)


def test_certifying_costs_a_fraction_of_solving(reports):
    solve = sum(r.solve_time for r in reports.values())
    check = sum(r.check_time for r in reports.values())
    assert check > 0 and solve > 0  # both measured; the ratio target lives in benchmarks/


def test_cli_json_contract_and_exit_codes():
    proc = subprocess.run(
        [sys.executable, "-m", "lander.cli", "crosscheck", "regulate-hover", "ascent",
         "--json"], capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    records = json.loads(proc.stdout)
    assert [r["problem"] for r in records] == ["regulate-hover", "ascent"]
    for rec in records:
        assert set(rec) == {"problem", "verdict", "passed", "methods", "checks"}
        assert rec["passed"] and rec["verdict"] == "pass"
        for m in rec["methods"].values():
            assert set(m) == {"status", "cost", "final_time", "solve_time"}
        for c in rec["checks"]:
            assert {"name", "method", "value", "tolerance", "tolerance_source", "verdict"} <= set(c)
            assert c["verdict"] == "pass" and c["tolerance"] <= CEILING
    assert "[1/2] regulate-hover" in proc.stderr  # progress lines
    # --jobs' default: one worker process per core (as memory holds), so on a machine with a
    # second core the two problems are solved at once
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert ("solving 2 problems in 2 worker processes" in proc.stderr) == (cores > 1), proc.stderr
    bad = subprocess.run([sys.executable, "-m", "lander.cli", "crosscheck", "nope"],
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 2 and "nope" in bad.stderr


def test_cli_report_writes_a_self_contained_page(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "lander.cli", "crosscheck", "ascent", "--report",
         str(tmp_path)], capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    page = (tmp_path / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 4 and "switching functions" in page
    assert "ascent" in proc.stdout and "pass" in proc.stdout


def test_no_transcription_fails_on_the_path_constrained_mission():
    """mission-flat touches the ground at touchdown: path impulses in all four costate maps.

    No check of any transcription fails, and the default two pass everything. Trapezoidal and
    multiple shooting on 100 intervals are honestly inconclusive on the bang-bang ascent (H
    constant to 0.7 % against a measured 2.6 %; their control changes only at nodes, so the
    switch time and the costate are known to one interval's resolution, 2 % and 3 %), never a
    pass they have not earned.
    """
    rep = crosscheck_problem(
        "mission-flat",
        methods=("trapezoidal", "hermite-simpson", "radau", "multiple-shooting"),
    )
    failed = [c.as_dict() for c in rep.checks if c.verdict is Verdict.FAIL]
    assert rep.verdict is not Verdict.FAIL, failed
    default = [c for c in rep.checks if c.method in ("hermite-simpson", "radau")]
    assert default and all(c.passed for c in default), [c.as_dict() for c in default]


def test_worker_processes_return_the_serial_reports(reports):
    """``lander crosscheck --jobs 2``: each problem in a worker, the same records and page.

    Each worker sends back a detached report (statuses, costs, checks; figures drawn there):
    every check's value, tolerance and verdict must equal the in-process run's bit for bit,
    since each problem builds its own NLPs and PMP systems either way.
    """
    import pickle

    from crosscheck.pipeline import DEFAULT_DIRECT
    from lander.cli.crosscheck_command import _solve_in_workers
    from lander.report import problem_figures

    names = ["regulate-hover", "nonlinear-hover"]
    got = _solve_in_workers(names, DEFAULT_DIRECT, None, 2, figures=True)
    assert [r.problem for r in got] == names
    for rep in got:
        serial = reports[rep.problem]

        def record(r):
            d = r.as_dict()
            for m in d["methods"].values():
                m.pop("solve_time")  # a wall time: the only field that may differ
            return d

        assert record(rep) == record(serial)
        captions = [c for c, _ in rep.figures]
        assert captions == [c for c, _ in problem_figures(serial)] and len(captions) >= 3
        assert all(png.startswith("iVBORw0KGgo") for _, png in rep.figures)  # PNG signature
        assert rep.phases == [] and all(m.result is None for m in rep.methods.values())
        pickle.dumps(rep)  # what a worker sends back


def test_an_error_in_a_worker_reaches_the_caller():
    """A worker's exception is raised by `_solve_in_workers` (the CLI then exits 70), and the
    problems not started yet are cancelled rather than solved."""
    from crosscheck.pipeline import DEFAULT_DIRECT
    from lander.cli.crosscheck_command import _solve_in_workers
    from ocp.errors import ProblemDefinitionError

    with pytest.raises(ProblemDefinitionError, match="no-such-problem"):
        _solve_in_workers(["no-such-problem", "no-such-problem-2", "nonlinear-hover"],
                          DEFAULT_DIRECT, None, 2, figures=False)  # fmt: skip
