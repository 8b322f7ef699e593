"""The seed report's reproduction page, generated at build time by running the studies.

Each study of `lander.studies` (the code behind ``lander reproduce``) runs once per docs
build; its tables (the report's value beside ours) become list-tables, their footnotes (the
errata) a list under each table, and its figures images. Nothing on the page is typed in by
hand, so the page cannot drift from what the code computes.
"""

from __future__ import annotations

import re
from pathlib import Path

_SPECIAL = re.compile(r"([\\`*_|])")


def _text(value) -> str:
    """A table cell or a note as inline reST: numbers as ``lander reproduce`` prints them."""
    if isinstance(value, float):
        value = f"{value:.4g}"
    return _SPECIAL.sub(r"\\\1", str(value)) or r"\ "


def _table(table) -> list[str]:
    lines = [f".. list-table:: {_text(table.title)}", "   :header-rows: 1", ""]
    for row in [table.columns, *table.rows]:
        lines.append(f"   * - {_text(row[0])}")
        lines += [f"     - {_text(cell)}" for cell in row[1:]]
    lines.append("")
    lines += [f"* {_text(note)}" for note in table.notes]
    return lines + [""]


def write_seed_page(srcdir: str | Path, run: bool = True) -> Path:
    """Run every study, write its figures and ``_generated/seed.inc``; return the page path.

    ``run=False`` (a quick local preview) writes a note in place of the studies.
    """
    from lander.output import OutputDir
    from lander.studies import discover

    generated = Path(srcdir) / "_generated"
    generated.mkdir(exist_ok=True)
    figures = generated / "seed-figures"
    page = generated / "seed.inc"
    if not run:
        page.write_text(".. note:: Built with LANDER_DOCS_QUICK=1: the studies were not run.\n")
        return page
    lines: list[str] = []
    with OutputDir(figures) as out:
        results = {part: mod.run(out, lambda msg: None) for part, mod in discover().items()}
    for res in results.values():
        title = _text(res.title)
        lines += [title, "-" * len(title), ""]
        if res.failures:
            lines += [".. warning::", ""]
            lines += [f"   {_text(f)}" for f in res.failures] + [""]
        for table in res.tables:
            lines += _table(table)
        for path in res.figures:
            rel = Path(path).resolve().relative_to(Path(srcdir).resolve())
            lines += [f".. image:: /{rel.as_posix()}", "   :width: 100%", ""]
    page.write_text("\n".join(lines))
    return page
