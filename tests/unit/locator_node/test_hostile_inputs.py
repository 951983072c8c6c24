"""Property-based tests: the public core functions meet random and hostile input with a result or
a clear ValueError/ConfigError/WindowError — never another exception, never a NaN dressed as a number."""

import math
import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bridge_model.config import ConfigError, ScourState
from locator_node.baseline import Baseline, threshold
from locator_node.buffer import SensorBuffer, WindowError
from locator_node.identify import fft_peak, free_decay_mode, matrix_pencil
from sensor_nodes.departure import DepartureDetector
from sensor_nodes.noise import noise_sigma

FS = 1000.0
# Derandomised (the same examples every run: a red CI is reproducible); SCOURWATCH_EXPLORE=N runs N
# fresh random examples per property to hunt for new failures.
_EXPLORE = int(os.environ.get("SCOURWATCH_EXPLORE", "0") or 0)
SETTINGS = settings(
    max_examples=_EXPLORE or 60,
    derandomize=not _EXPLORE,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
hostile = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-1e3, max_value=1e3),
    st.just(0.0),
)
signals = arrays(np.float64, st.integers(0, 3000), elements=hostile)


@SETTINGS
@given(signals, st.floats(0.1, 400.0), st.floats(1.0, 100.0))
def test_identification_never_crashes(x, lo, width):
    band = (lo, min(lo + width, 499.0))
    for call in (
        lambda: free_decay_mode(x, FS, band, 1.5, 250.0),
        lambda: fft_peak(x, FS, band),
    ):
        try:
            e = call()
        except ValueError:
            continue
        if e is not None:
            assert math.isfinite(e.frequency_hz) and band[0] * 0.9 <= e.frequency_hz <= band[1] * 1.1


@SETTINGS
@given(arrays(np.float64, st.integers(0, 400), elements=st.floats(-1e3, 1e3)), st.integers(1, 20))
def test_matrix_pencil_short_or_flat_input(x, order):
    try:
        poles, explained = matrix_pencil(x, 100.0, order)
        assert math.isnan(explained) or explained <= 1.0 + 1e-9
    except (ValueError, np.linalg.LinAlgError):
        return
    assert all(math.isfinite(p.frequency_hz) for p in poles)


@SETTINGS
@given(st.lists(st.tuples(hostile, hostile), max_size=12), hostile, hostile)
def test_baseline_score_is_finite_or_none(samples, f, s):
    b = Baseline()
    for fi, si in samples:
        b.add("S1", "M4", fi, si)
    try:
        sc = b.score("S1", "M4", f, s)
    except ValueError:
        return
    if sc is not None:
        assert not math.isnan(sc.z) or not math.isfinite(f)


@SETTINGS
@given(hostile, st.integers(-2, 10), st.integers(-2, 50), st.integers(-1, 5))
def test_threshold_rejects_or_returns_a_number(rate, n, dof, persist):
    try:
        z = threshold(rate, n, dof, persist)
    except ValueError:
        return
    assert math.isfinite(z) and z > 0


@SETTINGS
@given(st.lists(st.text(max_size=12), max_size=4))
def test_scour_cli_items_give_config_errors(items):
    try:
        ScourState.parse(items)
    except ConfigError:
        pass


@SETTINGS
@given(hostile, hostile)
def test_noise_sigma_rejects_bad_snr(snr, power):
    try:
        s = noise_sigma(snr, abs(power) if math.isfinite(power) else 1.0)
    except ValueError:
        return
    assert math.isfinite(s) and s >= 0


@SETTINGS
@given(
    st.lists(st.tuples(st.integers(-5, 5000), signals), max_size=6),
    st.integers(-10, 6000),
    st.integers(-10, 600),
)
def test_sensor_buffer_and_departure_detector_survive_any_block_stream(blocks, start, n):
    buf = SensorBuffer(FS)
    det = DepartureDetector(FS)
    for first, x in blocks:
        try:
            buf.add(first, x)
        except (ValueError, WindowError):
            pass
        try:
            det.feed(np.nan_to_num(x), max(first, 0))
        except ValueError as exc:  # a gap, overlap, stuck or clipped stretch is named, never absorbed
            assert any(kind in str(exc) for kind in ("gap or overlap", "stuck channel", "clipped at"))
    try:
        w = buf.window(start, n)
        assert np.all(np.isfinite(w))
    except (ValueError, WindowError):
        pass
