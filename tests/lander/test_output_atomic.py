"""`OutputDir`: every file complete or absent; a failed run leaves the earlier result intact.

The full disk is simulated by a writer that writes part of its data and then fails with
``OSError(ENOSPC)``, as ``write(2)`` does when the device fills up mid-file.
"""

from __future__ import annotations

import errno
import json
import os

import numpy as np
import pytest

from lander.output import OutputDir, OutputError

MANIFEST = ".lander-manifest.json"


def _full_disk_after(n_bytes: int):
    """A writer that writes ``n_bytes`` of a CSV and then hits a full disk."""

    def writer(path):
        with open(path, "w") as fh:
            fh.write("t,x\n0.0,1.23456789"[:n_bytes])
            fh.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    return writer


def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


def test_full_disk_mid_write_leaves_no_partial_file_and_the_earlier_result(tmp_path):
    earlier = OutputDir(tmp_path)
    table = np.array([[0.0, 1.0], [1.0, 2.0]])
    earlier.write("trajectory.csv", lambda p: np.savetxt(p, table, delimiter=","))
    before = (tmp_path / "trajectory.csv").read_bytes()
    manifest_before = (tmp_path / MANIFEST).read_text()

    out = OutputDir(tmp_path)
    with pytest.raises(OutputError) as err:
        out.write("trajectory.csv", _full_disk_after(12))
    assert err.value.errno == errno.ENOSPC and "trajectory.csv" in str(err.value)
    assert "\n" not in str(err.value)  # one line
    # The earlier result is intact, under its name; no temporary file is left behind.
    assert (tmp_path / "trajectory.csv").read_bytes() == before
    assert _listing(tmp_path) == [MANIFEST, "trajectory.csv"]
    assert (tmp_path / MANIFEST).read_text() == manifest_before


def test_full_disk_for_a_new_file_leaves_nothing_under_its_name(tmp_path):
    out = OutputDir(tmp_path)
    with pytest.raises(OutputError):
        out.write("report.html", _full_disk_after(5))
    assert not (tmp_path / "report.html").exists()
    assert not any(p.name.startswith(".report") for p in tmp_path.iterdir())
    assert out.written == []


def test_a_failed_run_replaces_none_of_the_earlier_files(tmp_path):
    with OutputDir(tmp_path) as first:
        first.write_text("summary.json", json.dumps({"run": 1}))
        first.write_text("trajectory.csv", "t\n1\n")
    # The second run writes summary.json completely, then fails on the CSV (disk full):
    # the transaction leaves *both* earlier files in place, not a mix of two runs.
    with pytest.raises(OutputError):
        with OutputDir(tmp_path) as second:
            second.write_text("summary.json", json.dumps({"run": 2}))
            second.write("trajectory.csv", _full_disk_after(3))
    assert json.loads((tmp_path / "summary.json").read_text()) == {"run": 1}
    assert (tmp_path / "trajectory.csv").read_text() == "t\n1\n"
    assert _listing(tmp_path) == [MANIFEST, "summary.json", "trajectory.csv"]


def test_an_exception_in_the_run_discards_its_staged_files(tmp_path):
    with pytest.raises(RuntimeError):
        with OutputDir(tmp_path) as out:
            out.write_text("summary.json", "{}")
            raise RuntimeError("the solve crashed")
    assert _listing(tmp_path) == []


def test_the_manifest_is_written_last_and_lists_only_complete_files(tmp_path):
    seen = {}

    def writer(path):
        # While the file is being written, the manifest does not list it.
        seen["listed"] = (tmp_path / MANIFEST).exists() and "a.txt" in json.loads(
            (tmp_path / MANIFEST).read_text()
        )
        open(path, "w").write("complete")

    with OutputDir(tmp_path) as out:
        out.write("a.txt", writer)
        assert not (tmp_path / "a.txt").exists()  # staged until the run ends
    assert seen["listed"] is False
    assert json.loads((tmp_path / MANIFEST).read_text()) == ["a.txt"]
    assert (tmp_path / "a.txt").read_text() == "complete"


def test_an_unwritable_folder_fails_at_construction(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OutputError) as err:
        OutputDir(blocker)
    assert "not a folder" in str(err.value)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):  # running as root: permissions do not apply
            pytest.skip("permissions are not enforced for this user")
        with pytest.raises(OutputError) as err:
            OutputDir(locked / "sub")
        assert "cannot write to the folder" in str(err.value)
    finally:
        locked.chmod(0o700)


def test_a_figure_is_written_atomically(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = OutputDir(tmp_path).savefig(fig, "plot.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert _listing(tmp_path) == [MANIFEST, "plot.png"]
