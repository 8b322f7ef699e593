"""Sphinx configuration of the lander-guidance documentation.

Built in CI with warnings as errors (``sphinx-build -W -b html docs docs/_build/html``). Two
pages are generated at build time from the code, so they cannot drift from it: the table of
the certificate's checks (`crosscheck.residuals.DESCRIPTIONS` and the tolerance constants) and
the command-line reference (sphinx-argparse on `lander.cli.build_parser`). The examples
gallery runs every script of ``examples/`` (sphinx-gallery) and shows the figures each writes.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

project = "lander-guidance"
author = "the lander-guidance developers"
copyright = "2026, " + author
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated/*.inc"]
html_theme = "alabaster"
html_theme_options = {"description": "two-way optimal guidance, certified", "fixed_sidebar": True}
html_static_path: list[str] = []
# the docs link to the source only through the repository's own files
html_show_sourcelink = False

autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
myst_heading_anchors = 3
intersphinx_mapping: dict = {}  # no network on the build machine
nitpicky = False


# --- the examples gallery (hooks in _gallery.py) -------------------------------------------
sys.path.insert(0, str(Path(__file__).resolve().parent))
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/\d\d_",
    "reset_argv": "_gallery.example_argv",
    "image_scrapers": ("_gallery.written_figures",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
}


# --- pages generated from the code ----------------------------------------------------------
def _checks_table(app) -> None:
    """``_generated/checks.rst``: each PMP condition, its residual and the constants."""
    from crosscheck.certificate import SAFETY
    from crosscheck.measure import MARGIN
    from crosscheck.residuals import DESCRIPTIONS, JUMP_FLOOR
    from crosscheck.verdict import CEILING

    lines = [
        ".. list-table:: The certificate's conditions (``crosscheck.residuals.DESCRIPTIONS``)",
        "   :header-rows: 1",
        "   :widths: 25 75",
        "",
        "   * - check",
        "     - residual (relative)",
    ]
    for name, text in DESCRIPTIONS.items():
        lines += [f"   * - ``{name}``", f"     - ``{text}``"]
    lines += [
        "",
        f".. |CEILING| replace:: {CEILING:g}",
        f".. |MARGIN| replace:: {MARGIN:g}",
        f".. |SAFETY| replace:: {SAFETY:g}",
        f".. |JUMP_FLOOR| replace:: {JUMP_FLOOR:g}",
        "",
    ]
    out = Path(app.srcdir) / "_generated"
    out.mkdir(exist_ok=True)
    _write_if_changed(out / "checks.inc", "\n".join(lines))


def _write_if_changed(path: Path, text: str) -> None:
    # an unchanged file keeps its mtime, so an incremental build does not redo every page
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def _epilogs(app) -> None:
    """``_generated/epilogs.inc``: each subcommand's epilog, verbatim as ``--help`` prints it
    (sphinx-argparse would parse it as reST, and the epilogs are aligned plain-text tables)."""
    from lander.cli import _commands

    lines = []
    for mod in _commands():
        epilog = getattr(mod, "EPILOG", None)
        if epilog:
            title = f"lander {mod.COMMAND}"
            lines += [title, "~" * len(title), "", ".. code-block:: text", ""]
            lines += [f"   {line}" if line else "" for line in epilog.splitlines()] + [""]
    out = Path(app.srcdir) / "_generated"
    out.mkdir(exist_ok=True)
    _write_if_changed(out / "epilogs.inc", "\n".join(lines))


def _seed_report(app) -> None:
    from _seed import write_seed_page

    # LANDER_DOCS_QUICK=1 (a local preview) leaves the studies out; CI builds everything
    write_seed_page(app.srcdir, run=not os.environ.get("LANDER_DOCS_QUICK"))


def setup(app):
    app.connect("builder-inited", _checks_table)
    app.connect("builder-inited", _epilogs)
    app.connect("builder-inited", _seed_report)
