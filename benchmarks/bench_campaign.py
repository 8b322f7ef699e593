"""Campaign execution: parallel speed-up and the engine's per-sample overhead.

Both use a cheap closed-loop campaign of ``mars-min-fuel`` (20 intervals, a re-plan every
20 s, zero dispersions: every sample is the same pinpoint P4 flight of ~12 SOCPs, so the
timings are not spread by fallbacks; with 0.3 kg of propellant margin even 5 m / 0.2 m/s
dispersions send most flights to the costlier P3) so that 200 samples fit in minutes; the
guidance of every worker is built and primed before the clock starts
(`lander.campaign.tasks.prime_worker`), and the Dask clusters are started before it too,
so the ratios are those of the engine, not of start-up.

``campaign-scaling``: wall time of 200 samples on a LocalCluster of 1 process / the same on 2
processes (a speed-up; this machine has 2 cores).

``campaign-overhead``: wall time per sample of a 1-process campaign (Dask scheduling, pickling,
the Parquet chunks, progress) / the wall time per sample of flying the same samples directly in
this process with `ClosedLoopLanding.fly`.
"""

from __future__ import annotations

import logging
import tempfile
import time
import tomllib

from _harness import Benchmark

from lander.campaign import dispersion, parse_config, run_campaign, sample_values
from lander.campaign.tasks import _landing, prime_worker

CONFIG = """
[campaign]
problem = "mars-min-fuel"
samples = {samples}
seed = 3
chunk_size = 25

[guidance]
intervals = 20
period = 20.0

[dispersions]
position_sigma = [0.0, 0.0, 0.0]
velocity_sigma = [0.0, 0.0, 0.0]
mass_sigma = 0.0
thrust_scale_sigma = 0.0
pointing_sigma = [0.0, 0.0, 0.0]
isp_scale_sigma = 0.0
disturbance_bias_max = 0.0
gust_amplitude_max = 0.0
nav_position_sigma = 0.0
nav_velocity_sigma = 0.0
"""


def _config(samples: int):
    return parse_config(tomllib.loads(CONFIG.format(samples=samples)))


def _timed_campaign(config, workers: int) -> float:
    from distributed import Client, LocalCluster

    with LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster, Client(cluster) as client:  # fmt: skip
        client.wait_for_workers(workers)
        client.run(prime_worker, config.as_dict())
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            frame = run_campaign(config, out=out, client=client, progress=False)
            wall = time.perf_counter() - t0
    assert len(frame) == config.samples
    return wall


def _scaling() -> Benchmark:
    config = _config(200)

    def measure() -> dict:
        one = _timed_campaign(config, 1)
        two = _timed_campaign(config, 2)
        return {"ratio": one / two, "subject_s": two, "baseline_s": one}

    info = {"samples": 200, "note": "ratio = wall(1 worker) / wall(2 workers), a speed-up"}
    return Benchmark(target=">= 1.7", measure=measure, repeats=1, warmup=0, info=info)


def _overhead() -> Benchmark:
    n = 40
    config = _config(n)
    landing = _landing(config)
    values = sample_values(config, n)

    def measure() -> dict:
        t0 = time.perf_counter()
        for v in values:
            landing.fly(dispersion(v, config.dispersions))
        bare = (time.perf_counter() - t0) / n
        engine = _timed_campaign(config, 1) / n
        return {"ratio": engine / bare, "subject_s": engine, "baseline_s": bare}

    info = {"samples": n, "note": "per-sample wall: 1-worker campaign / direct fly() calls"}
    return Benchmark(target="<= 1.15", measure=measure, repeats=1, warmup=0, info=info)


BENCHMARKS = {
    "campaign-scaling": _scaling,
    "campaign-overhead": _overhead,
}
