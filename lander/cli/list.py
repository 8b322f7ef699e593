"""``lander list [--json]``: the catalogue of built-in problems."""

from __future__ import annotations

import json

from lander import catalogue

COMMAND = "list"
ORDER = 10
HELP = "List the catalogue of built-in problems, one line each."


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print a JSON list")


def run(args) -> int:
    entries = catalogue.entries()
    if args.json:
        rows = [{"name": e.name, "kind": e.kind, "summary": e.summary, "source": e.source,
                 "default": e.default} for e in entries]  # fmt: skip
        print(json.dumps(rows, indent=1))
        return 0
    width = max(len(e.name) for e in entries)
    kind_width = max(len(e.kind) for e in entries)
    for e in entries:
        optin = "" if e.default else " (opt-in: lander crosscheck " + e.name + ")"
        print(f"{e.name:<{width}}  {e.kind:<{kind_width}}  {e.summary}{optin}")
    return 0
