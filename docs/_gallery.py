"""The examples gallery's hooks, named by string in ``conf.py`` so Sphinx can cache its config.

Every example takes the folder for its figures as ``argv[1]`` and closes its figures after
saving them: the gallery hands each script its own folder (`example_argv`) and shows the PNG
files the script wrote there (`written_figures`, a sphinx-gallery image scraper).
"""

from __future__ import annotations

import shutil
from pathlib import Path

FIGURES = Path(__file__).resolve().parent / "_build" / "example-figures"
_shown: dict[str, set[Path]] = {}


def _folder(src_file: str) -> Path:
    return FIGURES / Path(src_file).stem


def example_argv(gallery_conf, script_vars) -> list[str]:
    """``argv[1:]`` of an example: a fresh, empty folder for its figures."""
    out = _folder(script_vars["src_file"])
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    _shown[str(out)] = set()
    return [str(out)]


def written_figures(block, block_vars, gallery_conf) -> str:
    """The PNG files the example has written since the last code block, as gallery images."""
    from sphinx_gallery.scrapers import figure_rst

    out = _folder(block_vars["src_file"])
    shown = _shown.setdefault(str(out), set())
    names = []
    for png in sorted(out.glob("*.png")):
        if png not in shown:
            shown.add(png)
            dest = next(block_vars["image_path_iterator"])
            shutil.copyfile(png, dest)
            names.append(dest)
    return figure_rst(names, gallery_conf["src_dir"])
