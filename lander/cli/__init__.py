"""The ``lander`` command line.

Every module of this package that defines ``COMMAND`` is a subcommand: it provides ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int`` (and optionally ``EPILOG``, shown verbatim
at the end of its ``--help``). Adding a subcommand is adding a file.

Start-up: a subcommand module imports only light modules at its top (solvers, SciPy, CVXPY
and matplotlib inside the functions that use them), and `main` adds the arguments of the
chosen subcommand only, so ``lander --help`` costs little more than importing NumPy and
CasADi (benchmarks/bench_cli.py).

Exit codes: 0 success; 1 a solve or a check failed; 2 the run could not be carried out as
asked: bad arguments or configuration, an NLP too large for this machine's memory, an output
folder that cannot be written, or any other I/O error -- always one line on stderr
(``lander COMMAND: error: ...``), never a traceback, and for every user error before any solve.
70 is an internal error (a bug: one line, the traceback with ``LANDER_DEBUG=1``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Sequence

from ocp.errors import ProblemDefinitionError

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE", "EXIT_INTERNAL"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 70


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The subcommands' ``--help``: epilogs verbatim, and every option's default shown.

    An option whose default is neither None nor False gets `` (default: VALUE)`` unless its
    help already names the value in its own words (``argparse.ArgumentDefaultsHelpFormatter``
    would also print ``(default: None)`` and ``(default: False)``, which say nothing).
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if not action.option_strings or action.default in (None, False, argparse.SUPPRESS):
            return text
        shown = default_text(action.default)
        if "%(default)" in text or shown in text:
            return text
        return f"{text} (default: {shown.replace('%', '%%')})"


def default_text(default: object) -> str:
    """An option's default as its command line spells it (a list: space-separated)."""
    # (not `list`: the `list` subcommand module shadows the builtin in this package)
    if isinstance(default, Sequence) and not isinstance(default, str):
        return " ".join(map(str, default))
    return str(default)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block): ``lander solve: error: ...``."""

    def error(self, message: str):  # noqa: D401 - argparse's signature
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _commands():
    mods = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "COMMAND"):
            mods.append(mod)
    return sorted(mods, key=lambda m: getattr(m, "ORDER", 50))


def _chosen(argv: list[str] | None) -> str | None:
    """The subcommand named by ``argv`` ('' when none is), or None for a full parser."""
    if argv is None:
        return None
    return next((a for a in argv if not a.startswith("-")), "")


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The ``lander`` parser.

    Given the command line ``argv``, only the subcommand it names gets its arguments (their
    defaults and help texts may need that subcommand's heavy imports); without, every one.

    Parameters
    ----------
    argv : list of str, optional
        The command line (without the program name); None builds every subcommand (the
        documentation's command-line reference).

    Returns
    -------
    argparse.ArgumentParser
        The ``lander`` parser with its subcommands.
    """
    chosen = _chosen(argv)
    parser = _Parser(
        prog="lander",
        description="Optimal guidance of rocket landers, solved directly and indirectly "
        "and certified by each other.",
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )
    for mod in _commands():
        p = sub.add_parser(
            mod.COMMAND,
            help=mod.HELP,
            description=mod.HELP,
            epilog=getattr(mod, "EPILOG", None),
            formatter_class=_HelpFormatter,
        )
        if chosen is None or chosen == mod.COMMAND:
            mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


class _Version(argparse.Action):
    """``--version``: the installed version, looked up only when asked for (reading the
    distribution's metadata costs every other command ~35 ms of start-up)."""

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog} {_version()}")  # stdout, as argparse's own version action
        parser.exit()


def _version() -> str:
    """The installed distribution's version (``lander --version``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lander-guidance")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown (not installed)"


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> int:
    """Run the ``lander`` command: parse ``argv`` and run the chosen subcommand.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: `EXIT_OK`, `EXIT_FAILED` (a solve or a check failed), `EXIT_USAGE`
        (bad arguments or configuration, out of memory, an I/O error: one line on stderr),
        130 on an interrupt, `EXIT_INTERNAL` (a bug).
    """
    # (not `list(argv)`: the `list` subcommand module shadows the builtin in this package)
    argv = sys.argv[1:] if argv is None else [*argv]
    parser = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help (0) or a one-line argument error (2)
        return int(stop.code or 0) if not isinstance(stop.code, str) else EXIT_USAGE
    name = f"lander {args.command}"
    try:
        return int(args._run(args))
    except ProblemDefinitionError as err:
        print(f"{name}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as err:  # OutputError included: an unwritable folder, a full disk, ...
        text = err.strerror if err.strerror and not err.filename else str(err)
        print(f"{name}: error: {_one_line(text)}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print(f"{name}: error: out of memory (try fewer --intervals)", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # a bug, not a user error: one line, the traceback on request
        if os.environ.get("LANDER_DEBUG"):
            raise
        print(
            f"{name}: internal error: {type(err).__name__}: {_one_line(err)[:300]} "
            "(set LANDER_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
