"""A problem's report figures drawn in a forked child while the next problem solves.

``lander crosscheck --report DIR`` solves the problems one after another (``--jobs 1``), and
drawing one problem's figures (matplotlib's text layout and rasterisation, single-threaded)
takes about a third of its solve. Drawing needs nothing that the next solve changes, so a
forked child draws them from its copy of the full report (copy-on-write: no report is
pickled, only the PNGs come back) while this process solves the next problem on the other
core. The figures are the very ones `lander.report.problem_figures` draws in this process;
only where they are drawn changes.

At most one child runs at a time (a second one would contend with the solve for the
machine's two cores), so ``submit`` first waits for the previous child. Where the OS cannot
fork, or a child fails, the figures are drawn here instead, in this process, so that an
error in a figure surfaces with its own traceback.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any

# Seconds this run spent on figures, for benchmarks/_main_job.py: ``drawn_s`` drawing them
# (in the children or here), ``waited_s`` the part this process spent waiting or drawing
# itself (the figures' share of the user's wall time).
timings = {"drawn_s": 0.0, "waited_s": 0.0}


@dataclass
class _Child:
    report: Any  # a crosscheck.pipeline.ProblemReport
    pid: int
    path: str


@dataclass
class BackgroundFigures:
    """Draw each submitted report's figures in a forked child; `finish` attaches them.

    Parameters
    ----------
    enabled : bool
        Fork (default); False draws every report's figures in `submit`, in this process.
    """

    enabled: bool = True
    _running: _Child | None = None
    _done: list = field(default_factory=list)

    def submit(self, report) -> None:
        """Start drawing ``report``'s figures (its ``figures`` are set by `finish`)."""
        self._reap()
        if not (self.enabled and hasattr(os, "fork")):
            t0 = time.perf_counter()
            self._draw_here(report)
            timings["waited_s"] += time.perf_counter() - t0
            return
        fd, path = tempfile.mkstemp(prefix="lander-figures-", suffix=".pickle")
        os.close(fd)
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the child: draw, write, leave without the parent's exit handlers
            os._exit(_draw_to(report, path))
        self._running = _Child(report, pid, path)

    def finish(self) -> None:
        """Wait for the last child; every submitted report then carries its figures."""
        self._reap()

    def cancel(self) -> None:
        """Stop the running child, if any, and forget its figures (an error, or ^C, here)."""
        child, self._running = self._running, None
        if child is None:
            return
        try:
            os.kill(child.pid, signal.SIGKILL)
        except ProcessLookupError:  # already gone (^C reaches the child too)
            pass
        os.waitpid(child.pid, 0)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(child.path)

    def _reap(self) -> None:
        child, self._running = self._running, None
        if child is None:
            return
        t0 = time.perf_counter()
        _, status = os.waitpid(child.pid, 0)
        try:
            if os.waitstatus_to_exitcode(status) == 0:
                with open(child.path, "rb") as fh:
                    figures, seconds = pickle.load(fh)
                child.report.figures = figures
                timings["drawn_s"] += seconds
            else:  # draw here: the error, if any, is raised in this process
                self._draw_here(child.report)
        finally:
            os.unlink(child.path)
            timings["waited_s"] += time.perf_counter() - t0

    @staticmethod
    def _draw_here(report) -> None:
        # lazy: matplotlib (lander.report), only when figures are drawn
        from lander.report import problem_figures

        t0 = time.perf_counter()
        report.figures = problem_figures(report)
        timings["drawn_s"] += time.perf_counter() - t0


def _draw_to(report, path: str) -> int:
    """In the child: pickle (figures, seconds) to ``path``; the exit code (0: written)."""
    try:
        # lazy: matplotlib (lander.report), only when figures are drawn
        from lander.report import problem_figures

        t0 = time.perf_counter()
        figures = problem_figures(report)
        with open(path, "wb") as fh:
            pickle.dump((figures, time.perf_counter() - t0), fh)
        return 0
    except BaseException:  # noqa: BLE001 (the parent draws again and raises it there)
        return 1
