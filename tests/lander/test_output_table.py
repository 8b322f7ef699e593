"""`lander.output.print_table`: aligned, and never wider than the terminal it is meant for."""

from __future__ import annotations

import io

from lander.output import WIDTH, print_table


def _table(columns, rows, notes=(), width=WIDTH) -> str:
    out = io.StringIO()
    print_table("title", columns, rows, notes, file=out, width=width)
    return out.getvalue()


def test_a_narrow_table_is_printed_as_it_is():
    text = _table(["a", "bb"], [["x", 1.5], ["yyy", 2]])
    assert text.splitlines()[2:] == ["a    bb", "---  ---", "x    1.5", "yyy  2"]


def test_a_wide_table_wraps_its_cells_and_notes_and_keeps_every_word():
    columns = ["problem", "methods", "costs", "verdict"]
    rows = [["mission-platform", " / ".join(["shooting", "hermite-simpson", "radau"] * 3),
             " / ".join(["365.18692"] * 9), "INCONCLUSIVE"]]  # fmt: skip
    note = "a note " * 40
    text = _table(columns, rows, [note], width=80)
    lines = text.splitlines()
    assert max(len(ln) for ln in lines) <= 80
    assert len(lines) > 6  # the row took several lines
    words = " ".join(lines).split()
    for cell in [*columns, *rows[0], note]:
        for word in cell.split():
            assert word in words
    # the columns stay aligned: a cell and its continuation lines start under its header
    assert lines[1] == "title"
    at = lines[2].index("verdict")
    assert lines[4][at:] == "INCONCLUSIVE"
    assert lines[4].index("365.18692") == lines[5].index("365.18692") == lines[2].index("costs")
