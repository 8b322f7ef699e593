"""What ``lander --help``, ``lander COMMAND --help`` and ``lander --version`` show (issue 22)."""

from __future__ import annotations

import argparse
import subprocess
import sys
from importlib.metadata import version

import pytest

from lander.cli import build_parser, default_text, main


def subparsers() -> dict[str, argparse.ArgumentParser]:
    """Every subcommand's parser, with all its arguments (the full parser)."""
    top = build_parser()
    action = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def option_help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    """The help line of ``action`` as ``--help`` prints it (the parser's own formatter)."""
    formatter = parser._get_formatter()
    return " ".join(formatter._expand_help(action).split())


def test_version_is_the_installed_distributions(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"lander {version('lander-guidance')}\n"


def test_version_through_the_entry_point():
    proc = subprocess.run([sys.executable, "-m", "lander.cli", "--version"], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["lander", version("lander-guidance")]


@pytest.mark.parametrize("command", sorted(subparsers()))
def test_every_option_with_a_default_shows_it(command):
    parser = subparsers()[command]
    missing = []
    for action in parser._actions:
        if not action.option_strings or action.default in (None, False, argparse.SUPPRESS):
            continue
        if default_text(action.default) not in option_help(parser, action):
            missing.append(f"{action.option_strings[0]} (default {action.default!r})")
    assert not missing, f"lander {command} --help hides the default of: {', '.join(missing)}"


def test_the_help_check_can_fail():
    """An option added without its default in the help is reported by the check above (and
    the formatter adds it: ``(default: VALUE)``), while None / False defaults add nothing."""
    parser = subparsers()["land"]
    hold = next(a for a in parser._actions if "--hold" in a.option_strings)
    assert "(default: foh)" in option_help(parser, hold)
    json = next(a for a in parser._actions if "--json" in a.option_strings)
    assert "default" not in option_help(parser, json)
    bare = argparse.ArgumentParser()
    plain = bare.add_argument("--speed", default=3.5, help="speed")
    assert default_text(plain.default) not in option_help(bare, plain)
