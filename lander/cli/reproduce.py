"""``lander reproduce [PART ...] [--json] [--out DIR]``: the seed report's studies."""

from __future__ import annotations

import contextlib
import json
import sys
import time
import traceback

from lander.output import OutputDir, print_table
from lander.studies import discover

COMMAND = "reproduce"
ORDER = 20
HELP = (
    "Reproduce the seed report's studies (no PART: every part available), printing each table "
    "with the report's value beside ours and writing the figures into --out. Exit status: 0 "
    "when every solve of every study succeeded, 1 when one failed or a study raised (the "
    "others still run; failures are listed on stderr and under 'failures' in --json), 2 for "
    "bad arguments."
)


def add_arguments(parser) -> None:
    parser.add_argument(
        "parts", nargs="*", metavar="PART",
        help=f"parts to run, any of: {', '.join(discover())} (default: all)",
    )  # fmt: skip
    parser.add_argument("--json", action="store_true", help="print one JSON object and no tables")
    parser.add_argument("--out", metavar="DIR", help="folder for the PNG figures (created)")


def _jsonable(obj):
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return obj


def run(args) -> int:
    studies = discover()
    unknown = [p for p in args.parts if p not in studies]
    if unknown:
        print(
            f"lander reproduce: error: unknown part(s) {', '.join(unknown)}; "
            f"available: {', '.join(studies)}",
            file=sys.stderr,
        )
        return 2
    # The folder is checked writable before any study runs; its figures are moved into place
    # together when every part has finished (a failed run leaves earlier figures untouched).
    out = OutputDir(args.out) if args.out else None
    with out if out is not None else contextlib.nullcontext():
        results, failures = _run_parts(args, studies, out)
    for part, msgs in failures.items():
        for msg in msgs:
            print(f"[{part}] failed: {msg}", file=sys.stderr, flush=True)
    if args.json:
        payload = {p: r.data for p, r in results.items()}
        payload["failures"] = failures
        print(json.dumps(_jsonable(payload), indent=1))
    return 1 if failures else 0


def _run_parts(args, studies, out) -> tuple[dict, dict]:
    """Run the chosen parts: (results by part, failure messages by part)."""
    results, failures = {}, {}
    for part in args.parts or list(studies):
        start = time.perf_counter()
        print(f"[{part}] {studies[part].TITLE} ...", file=sys.stderr, flush=True)
        try:
            res = studies[part].run(out, lambda msg: print(f"  {msg}", file=sys.stderr, flush=True))
        except Exception as exc:  # noqa: BLE001 - reported, counted, and the others still run
            traceback.print_exc(file=sys.stderr)
            failures[part] = [f"the study raised {type(exc).__name__}: {exc}"]
            print(f"[{part}] FAILED", file=sys.stderr, flush=True)
            continue
        print(f"[{part}] done in {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        results[part] = res
        if res.failures:
            failures[part] = list(res.failures)
        if not args.json:
            print(f"\n=== {res.title} ===")
            for table in res.tables:
                print_table(table.title, table.columns, table.rows, table.notes)
            for path in res.figures:
                print(f"  figure: {path}")
    return results, failures
