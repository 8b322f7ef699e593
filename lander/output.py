"""Writing figures, tables and data into a user's output folder: atomically, never clobbering.

`OutputDir` keeps a manifest (``.lander-manifest.json``) of the complete files *it* wrote. It
overwrites only those; a file of the same name that it did not write is left alone and the new
file gets a suffixed name (``name-2.png``), reported in ``written``.

Every file is written to a temporary name in the same folder and moved onto its final name
with `os.replace` (atomic on POSIX and Windows within one file system), so a reader never sees
half a file and a failed write (full disk, I/O error, exception in the writer) leaves the
earlier file of that name as it was. The manifest is rewritten the same way *after* the files
it lists are complete.

Used as a context manager, an `OutputDir` is a transaction for a whole run: files are staged
under temporary names and moved into place only when the block ends without an exception; a
run that fails at any point leaves every earlier result untouched::

    with OutputDir("results") as out:      # the folder is checked writable here
        result = solve(...)                 # ... before any solve
        out.write_text("summary.json", text)
        out.savefig(fig, "trajectory.png")
    # both files are in place, then the manifest lists them
"""

from __future__ import annotations

import errno
import json
import os
import secrets
from collections.abc import Sequence
from pathlib import Path

__all__ = ["WIDTH", "OutputDir", "OutputError", "print_table"]

_MANIFEST = ".lander-manifest.json"


class OutputError(OSError):
    """A file could not be written (or the folder used); the message is one line."""


def _reason(err: OSError) -> str:
    return err.strerror or (errno.errorcode.get(err.errno, "") if err.errno else "") or str(err)


class OutputDir:
    """A folder into which the library writes complete files, never over one it did not write.

    Parameters
    ----------
    path : str or os.PathLike
        Created (with parents) if missing, then checked writable by creating and removing a
        probe file, so that a run fails before it solves anything.

    Raises
    ------
    OutputError
        The folder cannot be created or written.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        try:
            if self.path.exists() and not self.path.is_dir():
                raise OutputError(errno.ENOTDIR, f"{self.path} is not a folder")
            self.path.mkdir(parents=True, exist_ok=True)
            probe = self.path / f".lander-probe-{secrets.token_hex(4)}"
            probe.write_bytes(b"")
            probe.unlink()
        except OutputError:
            raise
        except OSError as err:
            raise OutputError(
                err.errno, f"cannot write to the folder {self.path}: {_reason(err)}"
            ) from None
        self._manifest_path = self.path / _MANIFEST
        try:
            data = json.loads(self._manifest_path.read_text())
            self._ours = {str(n) for n in data} if isinstance(data, list) else set()
        except (OSError, ValueError):
            self._ours = set()
        self._reserved: set[str] = set()
        self._staged: list[tuple[Path, Path]] = []  # (temporary, final) awaiting commit
        self._transaction = False
        self.written: list[Path] = []

    # -- the transaction ------------------------------------------------------------------
    def __enter__(self) -> OutputDir:
        self._transaction = True
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self._transaction = False
        if exc_type is None:
            self.commit()
        else:
            self.discard()

    def commit(self) -> None:
        """Move every staged file onto its final name, then rewrite the manifest."""
        staged, self._staged = self._staged, []
        done = 0
        try:
            for tmp, final in staged:
                os.replace(tmp, final)
                self._ours.add(final.name)
                done += 1
        except OSError as err:
            for tmp, _ in staged[done:]:
                _remove(tmp)
            self._write_manifest()
            raise OutputError(err.errno, f"cannot write {final}: {_reason(err)}") from None
        self._write_manifest()

    def discard(self) -> None:
        """Remove every staged file (the folder keeps its earlier content)."""
        for tmp, final in self._staged:
            _remove(tmp)
            if final in self.written:
                self.written.remove(final)
        self._staged = []

    # -- writing --------------------------------------------------------------------------
    def _final(self, name: str) -> Path:
        """The final path for ``name``: itself if free or ours, else the first free suffix."""
        if not name or Path(name).name != name or name == _MANIFEST:
            raise OutputError(errno.EINVAL, f"not a plain file name: {name!r}")
        candidate = self.path / name
        stem, suffix = candidate.stem, candidate.suffix
        k = 2
        while candidate.exists() and candidate.name not in self._ours:
            candidate = self.path / f"{stem}-{k}{suffix}"
            k += 1
        return candidate

    def write(self, name: str, writer) -> Path:
        """Write ``name`` atomically: ``writer(tmp_path)`` fills a temporary file.

        The temporary file lives in the same folder and keeps the suffix (writers such as
        ``numpy.savez`` and matplotlib read the format from it). Returns the final path.

        Raises
        ------
        OutputError
            The writer failed with an `OSError` (the temporary file is removed and no file
            of that name is changed). Other exceptions of the writer propagate unchanged,
            after the same clean-up.
        """
        final = self._final(name)
        tmp = final.with_name(f".{final.stem}.tmp-{secrets.token_hex(4)}{final.suffix}")
        try:
            writer(tmp)
            with open(tmp, "rb+") as fh:  # the data reach the disk before the rename
                os.fsync(fh.fileno())
            if self._transaction:
                self._staged.append((tmp, final))
            else:
                os.replace(tmp, final)
                self._ours.add(final.name)
                self._write_manifest()
        except OSError as err:
            _remove(tmp)
            raise OutputError(err.errno, f"cannot write {final}: {_reason(err)}") from None
        except BaseException:
            _remove(tmp)
            raise
        self.written.append(final)
        return final

    def write_text(self, name: str, text: str) -> Path:
        """Write a UTF-8 text file atomically; returns its path."""
        return self.write(name, lambda p: Path(p).write_text(text, encoding="utf-8"))

    def write_bytes(self, name: str, data: bytes) -> Path:
        return self.write(name, lambda p: Path(p).write_bytes(data))

    def savefig(self, fig, name: str, **kwargs) -> Path:
        """Save a matplotlib figure as ``name`` (PNG by default), atomically, and close it."""
        import matplotlib.pyplot as plt

        dpi = kwargs.pop("dpi", 110)
        try:
            return self.write(
                name, lambda p: fig.savefig(p, dpi=dpi, bbox_inches="tight", **kwargs)
            )
        finally:
            plt.close(fig)

    def _write_manifest(self) -> None:
        """Rewrite the manifest atomically; it lists only complete files that exist."""
        names = sorted(n for n in self._ours if (self.path / n).is_file())
        tmp = self.path / f".lander-manifest.tmp-{secrets.token_hex(4)}"
        try:
            tmp.write_text(json.dumps(names, indent=1))
            os.replace(tmp, self._manifest_path)
        except OSError as err:
            _remove(tmp)
            raise OutputError(
                err.errno, f"cannot write {self._manifest_path}: {_reason(err)}"
            ) from None


def _remove(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


# Columns of a terminal: `print_table` wraps its cells and notes to fit this many.
WIDTH = 100


def _fit(widths: list[int], cells: list[list[str]], width: int, sep: int) -> list[int]:
    """Column widths whose table, separators included, is at most ``width`` wide.

    The widest column gives way first, down to its longest word (a cell breaks between
    words); only when the words alone are too wide does a word break too.
    """
    widths = list(widths)
    words = [max((len(w) for row in cells for w in row[i].split()), default=1)
             for i in range(len(widths))]  # fmt: skip
    excess = sum(widths) + sep * (len(widths) - 1) - width
    for floor in (words, [1] * len(widths)):
        while excess > 0:
            room = [w - f for w, f in zip(widths, floor)]
            i = max(range(len(widths)), key=lambda k: (room[k] > 0, widths[k]))
            if room[i] <= 0:
                break
            widths[i] -= 1
            excess -= 1
    return widths


def print_table(
    title: str,
    columns: list[str],
    rows: list[list],
    notes: Sequence[str] = (),
    file=None,
    width: int = WIDTH,
):
    """Print an aligned plain-text table with a title and footnotes, at most ``width``
    columns wide: a table that is wider has its cells wrapped (each row then takes several
    lines, the columns still aligned), and every note is wrapped."""
    import sys
    import textwrap

    out = file or sys.stdout

    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    cells = [[fmt(c) for c in columns]] + [[fmt(v) for v in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(columns))]
    widths = _fit(widths, cells, width, sep=2)

    def lines(row):
        parts = [textwrap.wrap(c, w, break_on_hyphens=False) or [""] for c, w in zip(row, widths)]
        for k in range(max(len(p) for p in parts)):
            line = "  ".join((p[k] if k < len(p) else "").ljust(w) for p, w in zip(parts, widths))
            print(line.rstrip(), file=out)

    print(f"\n{title}", file=out)
    lines(cells[0])
    print("  ".join("-" * w for w in widths), file=out)
    for r in cells[1:]:
        lines(r)
    for n in notes:
        print(textwrap.fill(n, width, initial_indent="  note: ", subsequent_indent="        "),
              file=out)  # fmt: skip
