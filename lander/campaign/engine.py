"""Run a campaign on Dask distributed: submit every unfinished sample, collect rows as they
finish, write them in atomic Parquet chunks, show progress on stderr.

Execution: a `LocalCluster` of ``workers`` single-threaded processes by default (each sample is
CPU-bound Python and Clarabel; processes sidestep the GIL), or an existing cluster by
``scheduler`` address (``dask scheduler`` / ``dask worker``, or dask-jobqueue on Slurm: see
docs/campaigns.md), or a `distributed.Client` the caller owns.

Nothing finished is lost: rows are flushed every ``chunk_size`` rows or ``flush_seconds``, and
on any exit of the collecting loop (an exception, Ctrl-C, SIGTERM through the CLI's handler);
a resumed run (``resume=True``) skips every sample already on disk. Tasks whose worker dies
are re-run by the scheduler (``distributed.scheduler.allowed-failures``); a task that still
fails is not written, so a later ``resume`` runs it again.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from lander.campaign.config import CampaignConfig, data_dimensions, nominal_problem
from lander.campaign.sampling import DIMENSIONS, sample_values
from lander.campaign.store import ChunkWriter, finished_samples, read_rows, write_metadata
from lander.campaign.tasks import run_sample
from ocp.errors import ProblemDefinitionError

__all__ = ["CLOSED_LOOP_COLUMNS", "CROSSCHECK_COLUMNS", "columns", "run_campaign"]

CLOSED_LOOP_COLUMNS = (
    "status",
    "reason",
    "success",
    "landing_error",
    "touchdown_speed",
    "fuel",
    "planned_fuel",
    "final_time",
    "max_violation",
    "replans",
    "fallbacks",
    "margin_releases",
    "socp_solves",
    "solver_time",
    "message",
    "traj_t",
    "traj_r1",
    "traj_r2",
    "traj_r3",
    "traj_thrust",
)
CROSSCHECK_COLUMNS = (
    "status",
    "reason",
    "success",
    "verdict",
    "cost",
    "cost_gap",
    "max_violation",
    "methods_failed",
    "solver_time",
    "message",
)


def columns(config: CampaignConfig) -> list[str]:
    """Column order of a campaign's rows: inputs, results, timing."""
    inputs = ["sample", *(d[0] for d in DIMENSIONS), "nav_seed"]
    if config.kind == "crosscheck":
        dims = data_dimensions(config, nominal_problem(config))
        z = ["z_" + name.removesuffix("_sigma") for name, _ in dims]
        inputs = ["sample", "scale_seed", "initial_state", *z]
    results = CLOSED_LOOP_COLUMNS if config.kind == "closed-loop" else CROSSCHECK_COLUMNS
    return [*inputs, *results, "wall_time", "worker"]


def _values(config: CampaignConfig, n: int) -> list[dict]:
    if config.kind == "crosscheck":
        # lazy: the crosscheck stack (lander.runner: SciPy, every solver), for its kind only
        from lander.campaign.crosscheck_sample import crosscheck_values

        return crosscheck_values(config, n)
    return sample_values(config, n)


@contextlib.contextmanager
def _client(workers, scheduler, client):
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster

    if scheduler is not None:
        with Client(scheduler) as c:
            yield c
        return
    with (
        LocalCluster(
            n_workers=workers or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def run_campaign(
    config: CampaignConfig,
    *,
    out: str | Path,
    samples: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    resume: bool = False,
    progress: bool = True,
    on_row=None,
    flush_seconds: float = 10.0,
    retries: int = 1,
) -> pd.DataFrame:
    """Run (or resume) a campaign and return every row of samples ``0..n-1``.

    Parameters
    ----------
    config : CampaignConfig
    out : path
        Campaign folder (`lander.campaign.store`).
    samples : int, optional
        Number of samples (default ``config.samples``).
    workers : int, optional
        Processes of the LocalCluster (default 1); exclusive with ``scheduler``/``client``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``).
    client : distributed.Client, optional
        A client the caller owns (not closed here).
    resume : bool
        Continue the campaign in ``out`` (skip the samples on disk).
    progress : bool
        tqdm bar on stderr (rate, ETA, failures).
    on_row : callable, optional
        ``on_row(row)`` after each row arrives (tests use it to kill a worker mid-run).
    flush_seconds : float
        Longest a finished row waits in memory before its chunk is written [s].
    retries : int
        Dask retries of a task that raised (a sample's own exceptions are rows already).

    Returns
    -------
    pandas.DataFrame
        One row per finished sample, sorted by ``sample``.
    """
    n = config.samples if samples is None else samples
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ProblemDefinitionError("samples", "a positive integer", n)
    if sum(x is not None for x in (workers, scheduler, client)) > 1:
        raise ProblemDefinitionError("workers", "only one of workers, scheduler, client", workers)
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ProblemDefinitionError("workers", "a positive integer", workers)
    cfg = config.as_dict()
    write_metadata(out, cfg, config.fingerprint(), resume)
    done = finished_samples(out)
    todo = [v for v in _values(config, n) if v["sample"] not in done]
    writer = ChunkWriter(out, columns(config))
    if todo:
        _execute(config, cfg, todo, writer, workers, scheduler, client, progress, on_row,
                 flush_seconds, retries)  # fmt: skip
    frame = read_rows(out)
    return frame[frame["sample"] < n].reset_index(drop=True) if len(frame) else frame


def _execute(config, cfg, todo, writer, workers, scheduler, client, progress, on_row,
             flush_seconds, retries) -> None:  # fmt: skip
    from distributed import as_completed

    bar = tqdm(
        total=len(todo), file=sys.stderr, disable=not progress, unit="sample",
        desc=f"campaign {config.problem}", dynamic_ncols=True,
    )  # fmt: skip
    buffer: list[dict] = []
    failures = lost = 0
    last = time.monotonic()
    try:
        with _client(workers, scheduler, client) as c:
            futures = [c.submit(run_sample, cfg, v, pure=False, retries=retries) for v in todo]
            for fut in as_completed(futures):
                try:
                    row = fut.result()
                except Exception as err:  # noqa: BLE001 - e.g. KilledWorker: resume re-runs
                    lost += 1
                    bar.write(f"campaign: a task failed ({type(err).__name__}: {err})")
                    continue
                buffer.append(row)
                failures += not row.get("success", False)
                bar.set_postfix(failures=failures, refresh=False)
                bar.update(1)
                if on_row is not None:
                    on_row(row)
                if len(buffer) >= config.chunk_size or time.monotonic() - last > flush_seconds:
                    writer.write(buffer)
                    buffer, last = [], time.monotonic()
    finally:
        writer.write(buffer)
        bar.close()
    if lost:
        print(f"campaign: {lost} sample(s) not run (resume to retry)", file=sys.stderr)
