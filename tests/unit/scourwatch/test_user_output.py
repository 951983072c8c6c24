"""Issue 16: progress in a log is whole lines (a tenth of the work each), not one endless \\r line."""

import io

from scourwatch.studies.progress import LineProgress, progress
from tests.support.paths import ROOT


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


def test_the_live_spectrum_finds_a_sinusoid_at_its_frequency_and_amplitude():
    """Issue 16: the Foxglove bridge's per-sensor spectra (Hann window, amplitude-corrected)."""
    import numpy as np

    from scourwatch.live.spectrum import amplitude_spectrum

    fs = 1000.0
    t = np.arange(int(8 * fs)) / fs
    f, a = amplitude_spectrum(0.02 * np.sin(2 * np.pi * 12.5 * t) + 0.003, fs)
    k = int(np.argmax(a))
    assert f[k] == 12.5 and abs(a[k] - 0.02) < 0.02 * 0.01  # on a bin: Hann's coherent gain exact
    assert max(f) <= 40.0 and amplitude_spectrum(np.array([np.nan] * 5), fs) == ([], [])


def test_the_foxglove_layout_only_reads_topics_the_bridge_serves():
    """docs/foxglove_layout.json: every panel's topic is a recorded contract topic or a live spectrum."""
    import json
    import re

    from msgs_schema import contract

    layout = json.loads((ROOT / "docs" / "foxglove_layout.json").read_text())
    served = {t.name for t in contract.all_topics() if t.recorded}
    served |= {f"/foxglove/spectrum/{s}" for s in contract.SENSORS}
    paths = re.findall(r'"(?:value|topicPath|topicToRender)": "(/[^"]*)"', json.dumps(layout))
    assert len(paths) >= 15
    for p in paths:
        topic = re.match(r"(/[A-Za-z0-9_/]+?)(?:\.|$)", p.replace('\\"', '"'))
        assert topic and topic.group(1) in served, p
