"""Locator cores: identification, windows, baseline, and location of 5 m scour from simulated passes."""

import numpy as np
import pytest

from bridge_model.config import BridgeConfig, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise
from locator_node.baseline import Baseline
from locator_node.buffer import SensorBuffer, WindowError
from locator_node.identify import fft_peak, free_decay_mode, matrix_pencil
from locator_node.locate import Locator, LocatorConfig
from scour_sim_node.config import PassSpec
from scour_sim_node.reference import reference_power
from scour_sim_node.vbi import Pass
from sensor_nodes.offline import sensor_windows

FS = 1000.0


def decay(t, f, zeta, amp=1.0, phase=0.0):
    w = 2 * np.pi * f
    return amp * np.exp(-zeta * w * t) * np.cos(w * np.sqrt(1 - zeta**2) * t + phase)


def test_pencil_recovers_two_modes_one_fft_bin_apart():
    t = np.arange(32_000) / FS
    f1, f2 = 1.43, 1.43 + 1 / 32
    x = decay(t, f1, 0.005) + 0.7 * decay(t, f2, 0.008, phase=1.0)
    x += np.random.default_rng(0).normal(0, 0.05 * x.std(), x.size)
    y = x[::25]  # 40 Hz is plenty for 1.4 Hz
    poles, explained = matrix_pencil(y, FS / 25, order=8)
    f = sorted(p.frequency_hz for p in poles if 1.3 < p.frequency_hz < 1.6)
    assert len(f) >= 2
    assert min(abs(np.array(f) - f1)) < 2e-3 and min(abs(np.array(f) - f2)) < 2e-3
    assert explained > 0.99
    # The FFT sees one merged peak strictly between them, ≥ 5 mHz from each; alone, the first
    # mode's peak is found within 5 mHz (the control: the merge is what moves it).
    fft = fft_peak(x, FS, (1.3, 1.6))
    assert fft is not None
    assert f1 + 5e-3 < fft.frequency_hz < f2 - 5e-3
    alone = decay(t, f1, 0.005)
    alone_fft = fft_peak(
        alone + np.random.default_rng(0).normal(0, 0.05 * alone.std(), t.size), FS, (1.3, 1.6)
    )
    assert alone_fft is not None and abs(alone_fft.frequency_hz - f1) < 5e-3


@pytest.mark.parametrize("snr", [20.0, 5.0])
def test_identify_local_mode_frequency_and_damping(snr):
    t = np.arange(3000) / FS
    x = decay(t, 12.1, 0.036) + 0.8 * decay(t, 7.73, 0.025, phase=0.4)  # M4 beside a strong M3
    x += np.random.default_rng(1).normal(0, np.sqrt(np.mean(x**2) / snr), x.size)
    est = free_decay_mode(x, FS, (6.6, 12.6), 1.5, 250.0, exclude_hz=((7.5, 7.96),))
    assert est is not None
    # Natural frequency |s|/2π. SNR is over the 3 s window, most of which is noise once the mode
    # has died (τ ≈ 0.37 s): 0.3 % at SNR 20, 0.5 % at SNR 5 — a third of one 1/32 Hz bin or less.
    assert est.frequency_hz == pytest.approx(12.1, rel=3e-3 if snr > 10 else 5e-3)
    assert est.damping_ratio == pytest.approx(0.036, abs=0.01)
    assert 0 < est.quality <= 1


def test_identify_rejects_bad_input():
    assert free_decay_mode(np.full(3000, np.nan), FS, (1, 2), 1.5, 250.0) is None
    with pytest.raises(ValueError, match="band"):
        free_decay_mode(np.zeros(3000), FS, (2, 1), 1.5, 250.0)


def test_sensor_buffer_flags_gaps_duplicates_and_nan():
    x = np.random.default_rng(0).normal(size=500)
    b = SensorBuffer(FS)
    b.add(0, x[:100])
    b.add(100, x[100:200])
    b.add(100, x[100:200])  # identical: repaired exactly
    assert b.problems == [] and b.notes == ["duplicate block at sample 100 (identical, dropped)"]
    b.add(100, x[100:200] + 1.0)  # differs: which one is true is unknown
    assert b.problems == ["duplicate block at sample 100 (differs)"]
    assert np.array_equal(b.window(50, 100), x[50:150]) and b.end_index == 200
    b.add(300, x[300:400])
    with pytest.raises(WindowError, match="gap: sample 200"):
        b.window(150, 200)
    b.add(400, np.array([1.0, np.nan]))
    with pytest.raises(WindowError, match="non-finite sample 401"):
        b.window(300, 102)


def test_baseline_round_trip(tmp_path):
    b = Baseline()
    for f in (12.0, 12.1, 12.2):
        b.add("S1", "M4", f)
    b.save(tmp_path / "b.json")
    c = Baseline.load(tmp_path / "b.json")
    assert c.mean("S1", "M4") == pytest.approx(12.1) and c.std("S1", "M4") == pytest.approx(0.1)
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="not a scourwatch baseline"):
        Baseline.load(tmp_path / "bad.json")


@pytest.fixture(scope="module")
def locator():
    reference = summarise(assemble(BridgeConfig())).frequencies_hz
    return Locator(reference, LocatorConfig(baseline_passes=3)), reference_power()


def windows_of(spec, snr, seed, power):
    r = Pass(spec).run()
    out = {}
    for s, sw in sensor_windows(r.accel, ["S1", "S2", "S3", "S4"], snr, seed, FS).items():
        assert sw.departure_index is not None
        out[s] = sw.window
    return out


def test_baseline_then_locate_5m_scour_at_each_location(locator):
    loc, power = locator
    for i, (speed, road) in enumerate([(30.0, "A"), (60.0, "B"), (100.0, "C")]):
        res = loc.process(windows_of(PassSpec(speed, road, 100 + i), 10.0, i, power), FS)
        assert res.learning and res.location == "none"
    assert not loc.learning()
    cases = {
        "none": ScourState(),
        "lhs": ScourState(lhs=5.0),
        "pier": ScourState(pier=5.0),
        "rhs": ScourState(rhs=5.0),
        "several": ScourState(5.0, 5.0, 5.0),
    }
    expected_supports = {
        "none": [],
        "lhs": ["lhs"],
        "pier": ["pier"],
        "rhs": ["rhs"],
        "several": ["lhs", "pier", "rhs"],
    }
    for k, (where, scour) in enumerate(cases.items()):
        for speed, snr in ((30.0, 20.0), (100.0, 5.0)):
            res = loc.process(windows_of(PassSpec(speed, "A", 7 + k, scour), snr, 3 + k, power), FS)
            assert res.location == where, (where, speed, snr, res.shifts_percent)
            assert res.supports == expected_supports[where]
    # The shifts read off the signals match the eigen analysis (Table 4: M4 −31.1 %, M6 −14.4 %).
    res = loc.process(windows_of(PassSpec(60.0, "A", 50, ScourState(lhs=5.0)), 10.0, 9, power), FS)
    assert res.shifts_percent["M4"] == pytest.approx(-31.1, abs=0.5)
