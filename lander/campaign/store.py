"""Results on disk: one row per sample, in Parquet chunks written atomically.

Layout of a campaign folder::

    OUT/campaign.json            the configuration and its fingerprint
    OUT/rows/chunk-00000.parquet ...   rows, one file per flushed chunk

A chunk is written to a temporary file in the same folder and moved into place with
`os.replace` (atomic on POSIX and Windows), so a reader (or a resumed run after the driver was
killed) sees either the whole chunk or none of it, never a torn file. A leftover ``*.tmp`` is
ignored and removed by the next writer.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ocp.errors import ProblemDefinitionError

__all__ = ["ChunkWriter", "arrow_schema", "finished_samples", "read_rows", "write_metadata"]

_INTS = {
    "sample",
    "nav_seed",
    "scale_seed",
    "replans",
    "fallbacks",
    "margin_releases",
    "socp_solves",
    "methods_failed",
}
_STRINGS = {"status", "reason", "message", "worker", "verdict"}
_BOOLS = {"success"}
_CHUNK = re.compile(r"chunk-(\d+)\.parquet$")


def _type(name: str) -> pa.DataType:
    if name in _INTS:
        return pa.int64()
    if name in _STRINGS:
        return pa.string()
    if name in _BOOLS:
        return pa.bool_()
    if name.startswith(("traj_", "z_")) or name == "initial_state":
        return pa.list_(pa.float64())
    return pa.float64()


def arrow_schema(columns: list[str]) -> pa.Schema:
    """The Parquet schema of a campaign's rows (types by column name; floats otherwise)."""
    return pa.schema([pa.field(c, _type(c)) for c in columns])


def atomic_write_table(table: pa.Table, path: Path) -> None:
    """Write ``table`` to ``path`` through a temporary file and `os.replace`."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class ChunkWriter:
    """Appends chunks ``rows/chunk-NNNNN.parquet`` with a fixed column list."""

    def __init__(self, out: str | os.PathLike, columns: list[str]) -> None:
        self.dir = Path(out) / "rows"
        self.dir.mkdir(parents=True, exist_ok=True)
        for stale in self.dir.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        self.columns = list(columns)
        self.schema = arrow_schema(self.columns)
        taken = [int(m.group(1)) for p in self.dir.iterdir() if (m := _CHUNK.search(p.name))]
        self.next = max(taken, default=-1) + 1

    def write(self, rows: list[dict]) -> Path | None:
        """Write ``rows`` as the next chunk (missing keys become nulls); returns its path."""
        if not rows:
            return None
        data = {c: [r.get(c) for r in rows] for c in self.columns}
        table = pa.table(data, schema=self.schema)
        path = self.dir / f"chunk-{self.next:05d}.parquet"
        atomic_write_table(table, path)
        self.next += 1
        return path


def read_rows(out: str | os.PathLike) -> pd.DataFrame:
    """Every finished row of the campaign in ``out``, sorted by sample (empty if none)."""
    d = Path(out) / "rows"
    files = sorted(p for p in d.glob("chunk-*.parquet")) if d.is_dir() else []
    if not files:
        return pd.DataFrame()
    frame = pd.concat([pq.read_table(p).to_pandas() for p in files], ignore_index=True)
    return frame.sort_values("sample", kind="stable").reset_index(drop=True)


def finished_samples(out: str | os.PathLike) -> set[int]:
    """Sample indices already on disk."""
    d = Path(out) / "rows"
    if not d.is_dir():
        return set()
    done: set[int] = set()
    for p in d.glob("chunk-*.parquet"):
        done.update(int(s) for s in pq.read_table(p, columns=["sample"]).column(0).to_pylist())
    return done


def write_metadata(out: str | os.PathLike, config_dict: dict, fingerprint: str, resume: bool):
    """Record the campaign in ``out/campaign.json``; refuse to mix two campaigns."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = out / "campaign.json"
    if meta.exists():
        old = json.loads(meta.read_text())
        if old.get("fingerprint") != fingerprint:
            raise ProblemDefinitionError(
                "--out", "a folder of the same campaign (configuration fingerprint)", str(out)
            )
        if not resume and finished_samples(out):
            raise ProblemDefinitionError(
                "--resume", "--resume to continue the campaign already in this folder", str(out)
            )
    text = json.dumps({"fingerprint": fingerprint, "config": config_dict}, indent=1)
    tmp = meta.with_name(".campaign.json.tmp")
    tmp.write_text(text)
    os.replace(tmp, meta)
