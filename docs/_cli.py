"""The ``lander`` parser as the CLI reference shows it.

sphinx-argparse parses every subcommand's epilog as reST; the epilogs are aligned plain-text
tables (``--help`` prints them verbatim), so the reference page shows them verbatim in their
own section (``conf._epilogs``) and this parser, otherwise `lander.cli.build_parser`'s own,
carries none.
"""

from __future__ import annotations

import argparse


def parser() -> argparse.ArgumentParser:
    """`lander.cli.build_parser` with the subcommands' epilogs removed."""
    from lander.cli import build_parser

    top = build_parser()
    for action in top._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                sub.epilog = None
    return top
