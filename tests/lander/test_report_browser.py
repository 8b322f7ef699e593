"""The main job's HTML report in a real browser: it loads, logs no console error, and every
figure decodes. The checker itself is shown to fail on a page with a broken figure and a
script error, so a pass means something."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from tests.lander import browser

needs_browser = pytest.mark.skipif(browser.available() is not None,
                                   reason=str(browser.available()))  # fmt: skip


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    proc = subprocess.run(
        [sys.executable, "-m", "lander.cli", "crosscheck", "regulate-hover", "--report",
         str(out)], capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc, out / "report.html"


@pytest.fixture(scope="module")
def report(run):
    return run[1]


def test_the_stdout_table_fits_in_100_columns(run):
    """issue 22: the table was 283 characters wide; the full rows are in --json and the page."""
    from lander.output import WIDTH

    lines = run[0].stdout.splitlines()
    assert WIDTH == 100 and max(len(ln) for ln in lines) <= WIDTH, run[0].stdout
    header = next(ln for ln in lines if ln.startswith("problem"))
    assert "verdict" in header.split()
    row = next(ln for ln in lines if ln.startswith("regulate-hover"))
    assert row.split()[1] == "pass"


def test_the_summary_verdict_is_next_to_the_problem_and_the_table_wraps(report):
    """The page keeps the verdict in view: second column, wrapping cells, and a scrolling
    box around the table if it still cannot fit (it was off-screen at 1400 px)."""
    page = report.read_text()
    summary = page[page.index("<table class='summary'>") :]
    header = re.findall(r"<th>([^<]*)</th>", summary[: summary.index("</tr>")])
    assert header[:2] == ["problem", "verdict"], header
    assert "<div class='scroll'><table class='summary'>" in page
    assert "div.scroll{max-width:100%;overflow-x:auto}" in page
    assert "table.summary td,table.summary th{white-space:normal}" in page
    start = summary.index("<tr class=")
    first = summary[start : summary.index("</tr>", start)]
    assert re.findall(r"<td>([^<]*)</td>", first)[0] == "pass", first


@needs_browser
def test_the_verdict_column_is_on_screen_at_1400_px(report):
    right, width = browser.evaluate(
        report,
        "const th = [...document.querySelectorAll('table.summary th')]"
        ".find(e => e.textContent === 'verdict');"
        "return [th.getBoundingClientRect().right, window.innerWidth];",
        window=(1400, 900),
    )
    assert right <= width, (right, width)


@needs_browser
def test_report_loads_cleanly_with_every_figure_decoded(report, tmp_path):
    seen = browser.load(report, screenshot=tmp_path / "report.png")
    assert seen.console_errors == []
    # every figure the page carries (costates, H and states for this problem) was loaded
    assert len(seen.images) == report.read_text().count("<img") >= 3, seen.images
    assert seen.broken_images == []
    assert "regulate-hover" in seen.text and "pass" in seen.text
    assert (tmp_path / "report.png").stat().st_size > 10_000


@needs_browser
def test_the_browser_check_fails_on_a_broken_figure_and_a_script_error(report, tmp_path):
    page = report.read_text()
    # the first figure's data replaced by bytes that are not a PNG; a call to nothing
    broken = re.sub(r"base64,[A-Za-z0-9+/=]{100}", "base64,AAAAAAAA", page, count=1)
    broken = broken.replace("</body>", "<script>no_such_function()</script></body>")
    bad = tmp_path / "broken.html"
    bad.write_text(broken)
    seen = browser.load(bad)
    assert len(seen.broken_images) == 1
    assert any("no_such_function" in e for e in seen.console_errors), seen.console_errors


def test_every_check_on_the_page_is_explained(report):
    """The legend of checks names what each check on the page measures: none is left blank."""
    page = report.read_text()
    legend = page[page.index("<details>") : page.index("</details>")]
    rows = re.findall(r"<tr><td class='src'>([^<]+)</td><td class='src'>([^<]*)</td></tr>", legend)
    assert rows and all(text.strip() for _, text in rows), rows
    shown = set(re.findall(r"<tr class='\w+'><td>([\w.]+)</td>", page))
    assert {name.rsplit(".", 1)[-1] for name in shown} <= {name for name, _ in rows}


def test_round_off_is_drawn_flat_and_overlapping_lines_stay_distinct():
    """A costate that is zero to round-off is not zoomed into its noise; two identical
    solutions get different widths, dashes and markers."""
    import matplotlib.pyplot as plt
    import numpy as np

    from lander.plots import floor_span, line_styles

    fig, ax = plt.subplots()
    ax.plot(np.linspace(0, 1, 50), 1e-15 * np.sin(np.arange(50.0)))
    floor_span(ax, scale=3.0)
    lo, hi = ax.get_ylim()
    assert hi - lo >= 3.0e-9 * (1 - 1e-12)  # the noise fills at most 1e-6 of the panel
    plt.close(fig)
    a, b = line_styles(["indirect", "radau"]).values()
    assert (a["lw"], a["ls"], a["marker"]) != (b["lw"], b["ls"], b["marker"])
