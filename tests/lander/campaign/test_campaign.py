"""Campaign engine: configuration, sampling, atomic Parquet chunks, resume, Dask execution."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lander.campaign import (
    CampaignConfig,
    ChunkWriter,
    DispersionSpec,
    parse_config,
    read_rows,
    run_campaign,
    sample_values,
    store,
    summarize,
)
from lander.cli import main
from ocp.errors import ProblemDefinitionError

ROOT = Path(__file__).resolve().parents[3]

# A cheap closed loop: 20 intervals, re-plans every 20 s (about five per flight).
SMALL = """
[campaign]
problem = "mars-min-fuel"
samples = {samples}
seed = 11
chunk_size = {chunk}

[guidance]
intervals = 20
period = 20.0

[dispersions]
position_sigma = [5.0, 5.0, 5.0]
velocity_sigma = [0.2, 0.2, 0.2]
"""
# Columns that depend on the run, not on the sample (timing and the worker's name).
RUN_COLUMNS = ["wall_time", "worker", "solver_time"]


def small_config(samples=6, chunk=2) -> CampaignConfig:
    import tomllib

    return parse_config(tomllib.loads(SMALL.format(samples=samples, chunk=chunk)))


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
        protocol="tcp",
    ) as cluster, Client(cluster) as c:  # fmt: skip
        yield c


@pytest.fixture(scope="module")
def reference(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    return run_campaign(small_config(), out=out, client=client, progress=False)


def _same_samples(a: pd.DataFrame, b: pd.DataFrame) -> None:
    a, b = a.drop(columns=RUN_COLUMNS), b.drop(columns=RUN_COLUMNS)
    assert list(a["sample"]) == list(b["sample"])
    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-9, atol=1e-9)


# -- configuration --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "cfg, key",
    [
        ({"campaign": {"sampels": 3}}, "campaign.sampels"),
        ({"dispersions": {"position_sigm": [1, 1, 1]}}, "dispersions.position_sigm"),
        ({"guidance": {"rate": 1.0}}, "guidance.rate"),
        ({"extra": {}}, "extra"),
    ],
)
def test_unknown_keys_are_rejected_by_name(cfg, key):
    with pytest.raises(ProblemDefinitionError, match=key.replace(".", r"\.")):
        parse_config(cfg)


def test_cli_rejects_an_unknown_key_with_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[campaign]\nproblem = "mars-min-fuel"\nseeed = 3\n')
    assert main(["campaign", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "campaign.seeed" in capsys.readouterr().err


@pytest.mark.parametrize(
    "cfg", [{"campaign": {"sampling": "grid"}}, {"campaign": {"problem": "nope"}},
            {"guidance": {"intervals": 1}}, {"dispersions": {"mass_sigma": -1.0}}],
)  # fmt: skip
def test_bad_values_are_rejected(cfg):
    with pytest.raises(ProblemDefinitionError):
        parse_config(cfg)


# -- sampling -------------------------------------------------------------------------------
@pytest.mark.parametrize("sampling", ["monte-carlo", "sobol", "latin-hypercube"])
def test_sampling_is_reproducible_from_the_seed(sampling):
    cfg = CampaignConfig(sampling=sampling, seed=5)
    a, b = sample_values(cfg, 64), sample_values(cfg, 64)
    assert a == b
    other = sample_values(CampaignConfig(sampling=sampling, seed=6), 64)
    assert a[0]["position_offset_1"] != other[0]["position_offset_1"]
    assert len({r["nav_seed"] for r in a}) == 64


@pytest.mark.parametrize("sampling", ["monte-carlo", "sobol"])
def test_plans_are_prefix_stable(sampling):
    cfg = CampaignConfig(sampling=sampling, seed=3)
    assert sample_values(cfg, 16) == sample_values(cfg, 32)[:16]


def test_sampled_distributions_match_the_spec():
    spec = DispersionSpec(position_sigma=(10.0, 20.0, 30.0), disturbance_bias_max=0.5)
    rows = sample_values(CampaignConfig(sampling="sobol", dispersions=spec, seed=1), 4096)
    frame = pd.DataFrame(rows)
    # Sobol with 4096 points: sample moments within 2 % of the distribution's.
    np.testing.assert_allclose(
        frame[[f"position_offset_{i}" for i in (1, 2, 3)]].std(), [10, 20, 30], rtol=0.02
    )
    b = frame["disturbance_bias_1"]
    assert b.min() >= -0.5 and b.max() <= 0.5
    np.testing.assert_allclose(b.var(), 1.0 / 3 * 0.25, rtol=0.02)  # uniform: (2a)^2 / 12


# -- Parquet chunks -------------------------------------------------------------------------
def test_a_chunk_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    w = ChunkWriter(tmp_path, ["sample", "fuel", "status", "traj_t"])
    w.write([{"sample": 0, "fuel": 1.0, "status": "LANDED", "traj_t": [0.0, 1.0]}])
    real = store.pq.write_table

    def crash(table, where):  # a torn write: half a file, then the process "dies"
        real(table, where)
        with open(where, "r+b") as fh:
            fh.truncate(os.path.getsize(where) // 2)
        raise OSError("disk full")

    monkeypatch.setattr(store.pq, "write_table", crash)
    with pytest.raises(OSError):
        w.write([{"sample": 1, "fuel": 2.0, "status": "LANDED", "traj_t": [0.0]}])
    monkeypatch.setattr(store.pq, "write_table", real)
    files = sorted(p.name for p in (tmp_path / "rows").iterdir())
    assert files == ["chunk-00000.parquet"], files  # no torn chunk, no temporary left
    frame = read_rows(tmp_path)
    assert list(frame["sample"]) == [0] and frame["traj_t"][0].tolist() == [0.0, 1.0]
    # A new writer continues the numbering; missing keys are nulls.
    ChunkWriter(tmp_path, ["sample", "fuel", "status", "traj_t"]).write([{"sample": 2}])
    assert list(read_rows(tmp_path)["sample"]) == [0, 2]


# -- running --------------------------------------------------------------------------------
def test_campaign_rows_and_summary(reference):
    f = reference
    assert list(f["sample"]) == list(range(6))
    statuses = ["LANDED", "LANDED_FALLBACK", "HARD_LANDING", "ABORTED", "OUT_OF_PROPELLANT"]
    assert f["status"].isin(statuses).all()
    # a flight is a success only if it reached the ground slowly enough
    assert not f["success"][f["touchdown_speed"] > 2.0].any()
    assert (f["replans"] >= 1).all() and (f["wall_time"] > 0).all()
    s = summarize(f)
    assert s["samples"] == 6
    assert abs(sum(s["failure_rate_by_reason"].values()) - s["failure_rate"]) < 1e-12
    landed = f[f["success"]]
    if len(landed):
        assert s["landing_error"]["p50"] == pytest.approx(np.median(landed["landing_error"]))


def test_interrupted_driver_resumes_without_loss_or_duplicate(client, reference, tmp_path):
    seen = []

    def stop_after_three(row):
        seen.append(row["sample"])
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(small_config(), out=tmp_path, client=client, progress=False,
                     on_row=stop_after_three)  # fmt: skip
    partial = read_rows(tmp_path)
    assert 3 <= len(partial) < 6  # the rows held in memory were flushed on the way out
    # Not resuming into a folder with rows is refused.
    with pytest.raises(ProblemDefinitionError, match="resume"):
        run_campaign(small_config(), out=tmp_path, client=client, progress=False)
    resumed = run_campaign(small_config(), out=tmp_path, client=client, progress=False,
                           resume=True)  # fmt: skip
    assert resumed["sample"].is_unique and len(resumed) == 6
    _same_samples(resumed, reference)
    _same_statistics(resumed, reference)


def _same_statistics(a, b) -> bool:
    sa, sb = summarize(a), summarize(b)
    sa.pop("wall_time_per_sample"), sb.pop("wall_time_per_sample")
    assert json.dumps(sa, sort_keys=True) == json.dumps(sb, sort_keys=True)
    return True


def test_cli_through_a_scheduler_address(client, reference, tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(SMALL.format(samples=6, chunk=4))
    addr = client.scheduler.address
    code = main(["campaign", str(cfg), "--scheduler", addr, "--out", str(tmp_path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code in (0, 1) and out["summary"]["samples"] == 6
    assert (tmp_path / "report" / "index.html").exists()
    assert (tmp_path / "summary.json").exists()
    _same_samples(read_rows(tmp_path), reference)


@pytest.mark.slow
def test_a_killed_worker_loses_no_sample(reference, tmp_path):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as c:  # fmt: skip
        c.wait_for_workers(2)
        pids = list(c.run(os.getpid).values())
        killed = []

        def kill_one(row):
            if not killed:  # mid-campaign: after the first row, one worker is SIGKILLed
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        frame = run_campaign(small_config(), out=tmp_path, client=c, progress=False,
                             on_row=kill_one)  # fmt: skip
    assert killed and frame["sample"].is_unique and len(frame) == 6
    _same_samples(frame, reference)


@pytest.mark.slow
def test_a_killed_driver_process_resumes(reference, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(SMALL.format(samples=6, chunk=1))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "lander.cli", "campaign", str(cfg), "--out", str(out),
           "--workers", "1"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(1200):  # the first chunk on disk, then SIGKILL (no chance to flush)
            if list((out / "rows").glob("chunk-*.parquet")) if (out / "rows").exists() else []:
                break
            time.sleep(0.25)
        os.killpg if False else proc.kill()
        proc.wait(60)
    finally:
        if proc.poll() is None:
            proc.kill()
    partial = read_rows(out)
    assert 1 <= len(partial) < 6
    done = subprocess.run(cmd + ["--resume", "--json"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr
    frame = read_rows(out)
    assert frame["sample"].is_unique and len(frame) == 6
    _same_samples(frame, reference)
    _same_statistics(frame, reference)


# -- crosscheck samples ---------------------------------------------------------------------
def test_a_crosscheck_sample_solves_the_dispersed_problem():
    from indirect import solve_riccati
    from lander.campaign.crosscheck_sample import (
        crosscheck_row,
        crosscheck_values,
        dispersed_problem,
    )

    cfg = CampaignConfig(kind="crosscheck", problem="regulate-hover", crosscheck_intervals=100,
                         crosscheck_relative_sigma=0.1, seed=4)  # fmt: skip
    values = crosscheck_values(cfg, 3)
    assert values == crosscheck_values(cfg, 3)  # reproducible
    problem = dispersed_problem(cfg, values[1])
    x0 = np.asarray(problem.initial_state, float)
    assert not np.allclose(x0, np.asarray(dispersed_problem(cfg, values[0]).initial_state))
    row = crosscheck_row(cfg, values[1])
    assert row["verdict"] == "pass" and row["success"], row["message"]
    # The row's cost is the dispersed problem's optimum: the Riccati value x0^T S(0) x0.
    exact = solve_riccati(problem).predicted_cost
    np.testing.assert_allclose(row["cost"], exact, rtol=1e-3)
    assert row["cost_gap"] < 1e-3
