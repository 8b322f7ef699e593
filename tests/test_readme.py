"""The README and the documentation pages say what the code does: their commands, links, names
and Python examples are real.

Every Python example of ``README.md`` and of ``docs/*.md`` / ``docs/*.rst`` runs exactly as
written; where the text shows what it prints (a ``text`` block right after it, introduced by
prose saying "prints"), the printed output must be that, character for character. An example
not meant to run says so in its first line (``# ... not run ...``: a sketch, or one that needs a
cluster). One with an ``if __name__ == "__main__":`` guard runs as a script, in a subprocess,
as its page tells the reader to run it.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import io
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "docs").glob("*.rst")])


@dataclass(frozen=True)
class Example:
    page: Path
    line: int
    code: str
    prints: str | None  # the output the page shows, or None when it shows none

    @property
    def id(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    @property
    def runs(self) -> bool:
        first = self.code.lstrip().splitlines()[0]
        return not (first.startswith("#") and "not run" in first)

    @property
    def is_script(self) -> bool:
        return 'if __name__ == "__main__":' in self.code


def _markdown_blocks(text: str):
    """(language, first line number, body, prose before it) of each fenced block."""
    lines = text.splitlines()
    k, prose = 0, []
    while k < len(lines):
        m = re.match(r"^(\s*)```(\S*)\s*$", lines[k])
        if not m:
            prose.append(lines[k])
            k += 1
            continue
        indent, lang, start = len(m.group(1)), m.group(2), k + 1
        k += 1
        body = []
        while not re.match(r"^\s*```\s*$", lines[k]):
            body.append(lines[k][indent:])
            k += 1
        k += 1
        yield lang, start + 1, "\n".join(body) + "\n", "\n".join(prose)
        prose = []


def _rst_blocks(text: str):
    lines = text.splitlines()
    k, prose = 0, []
    while k < len(lines):
        m = re.match(r"^(\s*)\.\. code-block:: *(\S+)\s*$", lines[k])
        if not m:
            prose.append(lines[k])
            k += 1
            continue
        lang, k = m.group(2), k + 1
        while k < len(lines) and not lines[k].strip():
            k += 1
        start, body = k, []
        indent = len(lines[k]) - len(lines[k].lstrip()) if k < len(lines) else 0
        while k < len(lines) and (not lines[k].strip() or lines[k].startswith(" " * indent)):
            body.append(lines[k][indent:])
            k += 1
        yield lang, start + 1, "\n".join(body).rstrip("\n") + "\n", "\n".join(prose)
        prose = []


def examples(page: Path) -> list[Example]:
    """The page's Python examples, each with the output it is shown to print."""
    blocks = list((_rst_blocks if page.suffix == ".rst" else _markdown_blocks)(page.read_text()))
    found = []
    for k, (lang, line, body, _) in enumerate(blocks):
        if lang != "python":
            continue
        shown = None
        if k + 1 < len(blocks):
            nxt_lang, _, nxt_body, between = blocks[k + 1]
            if nxt_lang == "text" and "prints" in between:
                shown = nxt_body
        found.append(Example(page, line, body, shown))
    return found


EXAMPLES = [ex for page in PAGES for ex in examples(page)]


def test_the_examples_are_found():
    """The parser finds what the pages hold (so a page's example cannot go untested)."""
    ids = {ex.id.split(":")[0] for ex in EXAMPLES}
    assert {"README.md", "docs/getting-started.rst", "docs/campaigns.md", "docs/design.md"} <= ids
    for page in PAGES:
        text = page.read_text()
        fences = text.count("```python") + text.count(".. code-block:: python")
        assert fences == sum(ex.page == page for ex in EXAMPLES), page
    readme = [ex for ex in EXAMPLES if ex.page.name == "README.md"]
    assert readme[0].prints == "SOLVED 2.25842\n3.01122\n"
    assert sum(not ex.runs for ex in EXAMPLES) == 2  # the design's sketch, the Slurm cluster


@pytest.mark.parametrize(
    "example", [ex for ex in EXAMPLES if ex.runs and not ex.is_script], ids=lambda ex: ex.id
)
def test_example_runs_as_written_and_prints_what_the_page_shows(example):
    out = io.StringIO()
    namespace: dict = {"__name__": "__main__"}
    with contextlib.redirect_stdout(out):
        exec(compile(example.code, example.id, "exec"), namespace)  # noqa: S102
    if example.prints is not None:
        assert out.getvalue() == example.prints, example.id


@pytest.mark.parametrize(
    "example", [ex for ex in EXAMPLES if ex.runs and ex.is_script], ids=lambda ex: ex.id
)
def test_script_example_runs_in_a_fresh_interpreter(example, tmp_path):
    """Saved as a file and run from the repository's layout (its ``examples/`` beside it), as
    the page says; the campaign example starts Dask workers, which import the script."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    script = tmp_path / "example.py"
    script.write_text(example.code)
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    if example.prints is not None:
        assert proc.stdout == example.prints
    if "run_campaign" in example.code:  # its status counts cover the samples it asked for
        counts = ast.literal_eval(proc.stdout.strip().splitlines()[-1])
        asked = int(re.search(r"samples=(\d+)", example.code).group(1))
        assert sum(counts.values()) == asked, proc.stdout


def test_the_campaign_example_without_its_guard_fails_as_the_page_says(tmp_path):
    """The reason the guard is there (docs/campaigns.md): without it the workers re-run the
    script and multiprocessing refuses to start them."""
    example = next(ex for ex in EXAMPLES if "run_campaign" in ex.code and ex.runs)
    body = example.code.split('if __name__ == "__main__":', 1)
    unguarded = body[0] + "\n".join(ln[4:] for ln in body[1].splitlines()[1:]) + "\n"
    unguarded = re.sub(r"samples=\d+", "samples=1", unguarded)
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    script = tmp_path / "unguarded.py"
    script.write_text(unguarded)
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert proc.returncode != 0
    assert "bootstrapping phase" in proc.stderr
    assert "bootstrapping phase" in (ROOT / "docs" / "campaigns.md").read_text()


def test_readme_has_the_two_commands_and_ci_runs_the_test_one():
    commands = re.findall(r"^    (pip install .*)$", README, flags=re.M)
    assert any("lander " in c for c in commands), commands
    test_cmds = [c for c in commands if "pytest" in c]
    assert len(test_cmds) == 1
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install .*pytest" in ci  # .ci/run extracts exactly this line


def test_readme_python_example_is_the_exact_optimum():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    namespace: dict = {}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102
    result = namespace["result"]
    assert result.success
    # Source: closed form of the scalar Riccati equation (tests/indirect/test_riccati.py):
    # S(0) for a = 0.7, b = 1.3, q = 2, r = 0.5, sf = 3, tf = 2.
    a, b, q, r, sf, tau = 0.7, 1.3, 2.0, 0.5, 3.0, 2.0
    beta = (a**2 + b**2 * q / r) ** 0.5
    sp, sm = r / b**2 * (a + beta), r / b**2 * (a - beta)
    e = 2.718281828459045 ** (-2 * beta * tau)
    S0 = (sp * (sf - sm) - sm * (sf - sp) * e) / ((sf - sm) - (sf - sp) * e)
    assert abs(result.predicted_cost - S0 * 1.5**2) < 1e-7 * S0 * 1.5**2
    assert abs(result.trajectory.costate[0, 0] - 2 * S0 * 1.5) < 1e-7 * S0
    # the digits the README shows are the closed form's, not only the solver's
    assert f"SOLVED {S0 * 1.5**2:.5f}\n{2 * S0 * 1.5:.5f}\n" in README


def test_every_link_of_the_readme_stays_inside_the_repository():
    """issue 22: the README pointed at ``../shared/design.md``, outside any clone."""
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    local = [t for t in targets if "://" not in t]
    assert "docs/design.md" in local
    for target in local:
        path = (ROOT / target).resolve()
        assert path.is_relative_to(ROOT) and path.exists(), target
    assert not re.findall(r"`\.\./[^`]*`", README)  # nor a path named in code style


def test_the_design_is_a_page_of_the_site():
    index = (ROOT / "docs" / "index.rst").read_text()
    toctree = index[index.index(".. toctree::") :]
    assert re.search(r"^   design$", toctree, flags=re.M)
    design = (ROOT / "docs" / "design.md").read_text()
    assert design.startswith("# Design: architecture, conventions and style")


def test_the_seed_builders_the_readme_lists_are_exported():
    """issue 22: ``from ocp.seed import mars_min_fuel`` raised ImportError."""
    import ocp.seed

    listed = re.search(r"built from `ocp\.seed` \(([^)]*)\)", README, flags=re.S)
    assert listed
    names = re.findall(r"`(\w+)`", listed.group(1))
    assert "mars_min_fuel" in names and len(names) >= 6
    for name in names:
        assert name in ocp.seed.__all__ and callable(getattr(ocp.seed, name)), name


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    from lander.cli import build_parser

    top = build_parser()
    action = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_every_option_of_every_command_is_in_the_readme_table():
    """issue 22: the table left out ``--intervals`` (crosscheck), ``--max-iter`` (solve) and
    ``--hold`` (land). ``--help`` and ``--json``, which every command has, are said once above
    the table; the generated reference (docs/cli.rst, from the parser) has the rest."""
    assert "Every command has `--help` and `--json`" in README
    rows = {m.group(1): m.group(0) for m in re.finditer(r"^\| `lander (\w+)[^\n]*$", README, re.M)}
    subs = _subcommands()
    assert set(rows) == set(subs)
    missing = []
    for name, parser in subs.items():
        for action in parser._actions:
            for flag in action.option_strings:
                if not flag.startswith("--") or flag in ("--help", "--json"):
                    continue
                if not re.search(rf"`[^`]*{re.escape(flag)}\b[^`]*`", rows[name]):
                    missing.append(f"lander {name} {flag}")
    assert not missing, "not in the README's command table: " + ", ".join(missing)
    cli = (ROOT / "docs" / "cli.rst").read_text()
    assert ":func: parser" in cli and "lander --version" in README


def test_the_default_output_folders_are_ignored_by_git():
    """A fresh clone's ``lander crosscheck --report lander-report`` (the README's command) and
    ``lander campaign`` (default --out) leave nothing untracked."""
    ignored = {ln.strip() for ln in (ROOT / ".gitignore").read_text().splitlines()}
    assert "lander-report/" in ignored
    out = next(a for a in _subcommands()["campaign"]._actions if "--out" in a.option_strings)
    assert f"{out.default}/" in ignored
    assert "--report lander-report" in README
