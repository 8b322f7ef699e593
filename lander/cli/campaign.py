"""``lander campaign``: a dispersion campaign on Dask, resumable, with statistics and figures.

::

    lander campaign CONFIG.toml [--samples N] [--workers K | --scheduler ADDRESS]
                    [--out DIR] [--resume] [--json]

CONFIG.toml is described in `lander.campaign.config` (unknown keys are an error naming the
key, exit 2). Rows go to ``DIR/rows/chunk-*.parquet`` (atomic chunks), the statistics to
``DIR/summary.json`` and the figures to ``DIR/report/index.html``. ``--resume`` continues a
campaign in DIR, skipping the finished samples. Without ``--scheduler`` a LocalCluster of K
processes runs the samples (default K = 1); ``--scheduler tcp://HOST:8786`` uses a running
cluster (``dask scheduler`` / ``dask worker``; dask-jobqueue for Slurm: docs/campaigns.md).
Exit 0 when every sample landed (or passed), 1 when some failed, 2 on bad arguments.
"""

from __future__ import annotations

import json
import signal
import sys

from lander.output import print_table
from ocp.errors import ProblemDefinitionError

COMMAND = "campaign"
ORDER = 45
HELP = "Dispersion campaign (closed-loop landings or crosschecks) on Dask, resumable."


def add_arguments(parser) -> None:
    parser.add_argument("config", metavar="CONFIG.toml", help="campaign configuration")
    parser.add_argument(
        "--samples",
        type=int,
        metavar="N",
        help="number of samples (default: the config's [campaign] samples)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="K", help="local worker processes (default 1)"
    )
    where.add_argument("--scheduler", metavar="ADDRESS", help="address of a Dask scheduler")
    parser.add_argument("--out", metavar="DIR", default="lander-campaign", help="output folder")
    parser.add_argument("--resume", action="store_true", help="continue the campaign in DIR")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _interrupt(signum, frame):  # SIGTERM -> the engine's finally flushes the rows it holds
    raise KeyboardInterrupt(f"signal {signum}")


def run(args) -> int:
    # lazy: pandas, pyarrow, tqdm and dask, not for `lander --help`'s start-up
    from lander.campaign import load_config, nominal_problem, run_campaign, summarize, write_report

    config = load_config(args.config)
    if args.samples is not None and args.samples < 1:
        raise ProblemDefinitionError("--samples", "a positive integer", args.samples)
    if args.workers is not None and args.workers < 1:
        raise ProblemDefinitionError("--workers", "a positive integer", args.workers)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        frame = run_campaign(
            config,
            out=args.out,
            samples=args.samples,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
        )
    except KeyboardInterrupt:
        print("lander campaign: interrupted; finished rows are on disk (--resume)", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
    problem = nominal_problem(config)
    vehicle = getattr(problem, "vehicle", None)
    target = getattr(problem, "target", (0.0, 0.0, 0.0))
    title = f"Campaign: {config.kind} {config.problem}, {len(frame)} samples (seed {config.seed})"
    print("lander campaign: writing the summary and figures", file=sys.stderr)
    report = write_report(frame, args.out, title=title, vehicle=vehicle, target=target)
    summary = summarize(frame)
    if args.json:
        print(json.dumps({"summary": summary, "out": str(args.out), "report": str(report)},
                         indent=1))  # fmt: skip
    else:
        _table(summary, title)
        print(f"\nrows: {args.out}/rows/   report: {report}")
    return 0 if summary.get("failure_rate", 1.0) == 0 else 1


def _table(s: dict, title: str) -> None:
    rows = [["samples", s["samples"], ""], ["failure rate", s["failure_rate"], ""]]
    for reason, rate in s["failure_rate_by_reason"].items():
        rows.append([f"  {reason}", rate, ""])
    for key in ("fallback_rate", "margin_release_rate"):
        if key in s:
            rows.append([key.replace("_", " "), s[key], ""])
    for col, unit in (("landing_error", "m"), ("touchdown_speed", "m/s"), ("fuel", "kg"),
                      ("cost_gap", "-"), ("max_violation", "-")):  # fmt: skip
        st = s.get(col) or {}
        for k in ("p50", "p90", "p99", "mean", "max"):
            if k in st:
                rows.append([f"{col} {k}", st[k], unit])
    print_table(title, ["statistic", "value", "unit"], rows)
