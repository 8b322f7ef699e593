"""The ``lander`` command line.

Every module of this package that defines ``COMMAND`` is a subcommand: it provides ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``. Adding a subcommand is adding a file.

Exit codes: 0 success, 1 a solve or a check failed, 2 bad arguments.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ocp.errors import ProblemDefinitionError

__all__ = ["main", "build_parser"]


def _commands():
    mods = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "COMMAND"):
            mods.append(mod)
    return sorted(mods, key=lambda m: getattr(m, "ORDER", 50))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lander",
        description="Optimal guidance of rocket landers, solved directly and indirectly "
        "and certified by each other.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for mod in _commands():
        p = sub.add_parser(mod.COMMAND, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except ProblemDefinitionError as err:
        print(f"lander {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
