"""``lander --help`` loads neither the solvers' heavy dependencies nor matplotlib (issue 12).

Start-up speed itself is a benchmark (``benchmarks/bench_cli.py``); this test pins the cause:
which modules a fresh process has imported after printing the help.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
HEAVY = ("scipy", "cvxpy", "clarabel", "matplotlib")

_PROBE = """
import json, sys
from lander.cli import main
try:
    main({argv!r})
except SystemExit:
    pass
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


def _loaded(argv: list[str]) -> list[str]:
    code = _PROBE.format(argv=argv, heavy=HEAVY)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_top_level_help_imports_nothing_heavy():
    assert _loaded(["--help"]) == []


@pytest.mark.parametrize("command", ["list", "land", "solve"])
def test_subcommand_help_imports_nothing_heavy(command):
    assert _loaded([command, "--help"]) == []


def test_lazy_packages_keep_their_public_names():
    code = (
        "import crosscheck, indirect, ocp, guidance.convex as gc\n"
        "from guidance.convex import closed_loop, lcvx, scp\n"
        "for pkg in (crosscheck, indirect, ocp, gc, lcvx, scp, closed_loop):\n"
        "    missing = [n for n in pkg.__all__ if not hasattr(pkg, n)]\n"
        "    assert not missing, (pkg.__name__, missing)\n"
        "    assert set(pkg.__all__) <= set(dir(pkg))\n"
        "from indirect import solve_riccati\n"
        "assert solve_riccati.__module__ == 'indirect.riccati'\n"
        "try:\n"
        "    crosscheck.no_such_name\n"
        "except AttributeError as err:\n"
        "    assert 'no_such_name' in str(err)\n"
        "else:\n"
        "    raise SystemExit('no AttributeError')\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_convex_subpackages_export_what_guidance_convex_exports():
    # every public name of guidance.convex is one of its subpackages' (the same object, from
    # the same module) or of the shared guidance.convex._clarabel, and nothing else
    code = (
        "import guidance.convex as gc\n"
        "from guidance.convex import closed_loop, lcvx, scp\n"
        "seen = {}\n"
        "for sub in (lcvx, scp, closed_loop):\n"
        "    for n in sub.__all__:\n"
        "        assert sub._EXPORTS[n] == gc._EXPORTS[n], n\n"
        "        assert getattr(sub, n) is getattr(gc, n), n\n"
        "        assert n not in seen, (n, seen.get(n), sub.__name__)\n"
        "        seen[n] = sub.__name__\n"
        "rest = {n: m for n, m in gc._EXPORTS.items() if n not in seen}\n"
        "assert rest == {'ClarabelOptions': 'guidance.convex._clarabel'}, rest\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_no_public_name_is_shadowed_by_a_submodule():
    # Importing a submodule binds it as an attribute of its package: a submodule named like a
    # public function (crosscheck/compare.py beside crosscheck.compare) replaced the function
    # with the module once anything had imported it.
    code = (
        "import importlib, pkgutil, types\n"
        "import crosscheck, indirect, lander, ocp, guidance.convex, guidance.direct\n"
        "from guidance.convex import closed_loop, lcvx, scp\n"
        "for pkg in (crosscheck, indirect, lander, ocp, guidance.convex, guidance.direct, lcvx,\n"
        "            scp, closed_loop):\n"
        "    subs = {m.name for m in pkgutil.iter_modules(pkg.__path__)}\n"
        "    for name in subs:\n"
        "        importlib.import_module(f'{pkg.__name__}.{name}')\n"
        "    bad = [n for n in pkg.__all__ if isinstance(getattr(pkg, n), types.ModuleType)]\n"
        "    assert not bad, (pkg.__name__, bad)\n"
        "assert callable(crosscheck.compare) and callable(crosscheck.certify)\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
