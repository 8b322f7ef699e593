"""Writing figures, tables and data into a user's output folder without clobbering anything.

`OutputDir` keeps a manifest (``.lander-manifest.json``) of the files *it* wrote. It overwrites
only those; a file of the same name that it did not write is left alone and the new file gets
a suffixed name (``name-2.png``), reported in ``written``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["OutputDir", "print_table"]

_MANIFEST = ".lander-manifest.json"


class OutputDir:
    """A folder into which the library writes files, never over a file it did not write."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self._manifest_path = self.path / _MANIFEST
        try:
            self._ours = set(json.loads(self._manifest_path.read_text()))
        except (OSError, ValueError):
            self._ours = set()
        self.written: list[Path] = []

    def target(self, name: str) -> Path:
        """The path to write ``name`` to: itself if free or ours, else the first free suffix."""
        candidate = self.path / name
        stem, suffix = candidate.stem, candidate.suffix
        k = 2
        while candidate.exists() and candidate.name not in self._ours:
            candidate = self.path / f"{stem}-{k}{suffix}"
            k += 1
        self._ours.add(candidate.name)
        self._manifest_path.write_text(json.dumps(sorted(self._ours), indent=1))
        self.written.append(candidate)
        return candidate

    def savefig(self, fig, name: str, **kwargs) -> Path:
        """Save a matplotlib figure as ``name`` (PNG by default) and close it."""
        import matplotlib.pyplot as plt

        path = self.target(name)
        fig.savefig(path, dpi=kwargs.pop("dpi", 110), bbox_inches="tight", **kwargs)
        plt.close(fig)
        return path


def print_table(title: str, columns: list[str], rows: list[list], notes: list[str] = (), file=None):
    """Print an aligned plain-text table with a title and footnotes."""
    import sys

    out = file or sys.stdout

    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    cells = [[fmt(c) for c in columns]] + [[fmt(v) for v in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(columns))]
    print(f"\n{title}", file=out)
    print("  ".join(c.ljust(w) for c, w in zip(cells[0], widths)), file=out)
    print("  ".join("-" * w for w in widths), file=out)
    for r in cells[1:]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)), file=out)
    for n in notes:
        print(f"  note: {n}", file=out)
