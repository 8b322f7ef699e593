"""The main job's HTML report in a real browser: it loads, logs no console error, and every
figure decodes. The checker itself is shown to fail on a page with a broken figure and a
script error, so a pass means something."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from tests.crosscheck import browser

pytestmark = pytest.mark.skipif(browser.available() is not None, reason=str(browser.available()))


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    proc = subprocess.run(
        [sys.executable, "-m", "crosscheck.cli", "crosscheck", "regulate-hover", "--report",
         str(out)], capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out / "report.html"


def test_report_loads_cleanly_with_every_figure_decoded(report, tmp_path):
    seen = browser.load(report, screenshot=tmp_path / "report.png")
    assert seen.console_errors == []
    # every figure the page carries (costates, H and states for this problem) was loaded
    assert len(seen.images) == report.read_text().count("<img") >= 3, seen.images
    assert seen.broken_images == []
    assert "regulate-hover" in seen.text and "pass" in seen.text
    assert (tmp_path / "report.png").stat().st_size > 10_000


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
