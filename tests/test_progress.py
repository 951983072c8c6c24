"""Issue 16: progress in a log is whole lines (a tenth of the work each), not one endless \\r line."""

import io

from scourwatch.progress import LineProgress, progress


def test_progress_into_a_file_is_ten_lines_without_carriage_returns():
    out = io.StringIO()
    with progress(200, "study passes", "passes", file=out) as bar:
        assert isinstance(bar, LineProgress)
        for _ in range(200):
            bar.update(1)
        bar.write("seed 3: FAIL: x")
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert len(lines) == 11 and lines[0].startswith("study passes: 20/200 passes (10 %")
    assert lines[9].startswith("study passes: 200/200 passes (100 %") and lines[10] == "seed 3: FAIL: x"


def test_a_disabled_or_empty_progress_prints_nothing():
    out = io.StringIO()
    with progress(50, "x", file=out, disable=True) as bar:
        bar.update(50)
    with progress(0, "y", file=out) as bar:
        bar.update(3)
    assert out.getvalue() == ""
