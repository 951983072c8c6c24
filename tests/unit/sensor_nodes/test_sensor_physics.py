"""Accelerometers in physical units (issue 13): the noise PSD is the datasheet's density and 1/f
corner, the range clips, the ADC quantises, the clock runs at its ppm — each checked against an
independent computation, with a stated tolerance."""

import numpy as np
import pytest
import scipy.signal

from bridge_model.config import ConfigError
from msgs_schema.samples import sample_problem
from scourwatch.graph.scenario import Scenario
from sensor_nodes.physics import UG, Accelerometer, SampleClock, SensorSpec, digitise, noise_psd

FW = 1000.0


def at_rest(spec: SensorSpec, seconds: float, seed: int = 3, block: int = 250) -> np.ndarray:
    """The sensor's output with the bridge at rest, fed block by block as the node is."""
    acc = Accelerometer(spec, FW, seed)
    n = round(seconds * FW)
    return np.concatenate([acc.feed(np.zeros(min(block, n - k))) for k in range(0, n, block)])


def band_ratio(y: np.ndarray, spec: SensorSpec, lo: float, hi: float, nperseg: int) -> float:
    """Welch PSD over [lo, hi] Hz against the specified PSD averaged over the same bins."""
    f, p = scipy.signal.welch(y, fs=spec.sample_rate_hz, nperseg=nperseg)
    sel = (f >= lo) & (f <= hi)
    return float(np.mean(p[sel]) / np.mean(noise_psd(spec, f[sel])))


@pytest.mark.parametrize("density", [0.3, 25.0])
def test_white_noise_psd_is_the_density(density):
    spec = SensorSpec(density)
    y = at_rest(spec, 300.0)
    # 10 %: the done-when; the estimate's own scatter over ~1500 averaged bins is ≈ 3 %.
    for lo, hi in ((1.0, 20.0), (20.0, 100.0), (100.0, 450.0)):
        assert band_ratio(y, spec, lo, hi, 4096) == pytest.approx(1.0, abs=0.10), (lo, hi)
    # σ = D·√(fs/2): 25 µg/√Hz at 1 kHz is 559 µg RMS (SPEC §9: ≈ 22·D).
    assert np.std(y) / UG == pytest.approx(density * np.sqrt(500.0), rel=0.02)


@pytest.mark.parametrize("corner", [0.5, 2.0])
def test_flicker_corner_is_where_the_psd_doubles(corner):
    spec = SensorSpec(20.0, flicker_corner_hz=corner)
    y = at_rest(spec, 1200.0)
    for lo, hi in ((corner / 8, corner / 4), (corner / 2, corner * 2), (20.0, 200.0)):
        assert band_ratio(y, spec, lo, hi, 2**15) == pytest.approx(1.0, abs=0.10), (lo, hi)
    # Independently: the mean PSD right at the corner is twice the white level.
    f, p = scipy.signal.welch(y, fs=FW, nperseg=2**15)
    sel = (f > 0.8 * corner) & (f < 1.25 * corner)
    assert np.mean(p[sel] * f[sel] / (f[sel] + corner)) / (20.0 * UG) ** 2 == pytest.approx(1.0, abs=0.10)


def test_same_seed_same_noise_whatever_the_blocks():
    spec = SensorSpec(10.0, flicker_corner_hz=1.0, clock_ppm=-30.0)
    a, b = at_rest(spec, 20.0, block=250), at_rest(spec, 20.0, block=977)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, at_rest(spec, 20.0, seed=4))


def test_range_clips_and_adc_quantises():
    spec = SensorSpec(range_g=2.0, adc_bits=16)
    step = 4.0 * 9.80665 / 2**16
    assert spec.adc_step == pytest.approx(step, rel=1e-12)
    x = np.linspace(-30.0, 30.0, 100_001)  # ±3 g
    y = digitise(spec, x)
    codes = y / step
    assert np.allclose(codes, np.round(codes), atol=1e-9)  # on the codes
    assert y.max() == pytest.approx(2.0 * 9.80665 - step) and y.min() == pytest.approx(-2.0 * 9.80665)
    inside = np.abs(x) < 19.0
    assert np.max(np.abs(y[inside] - x[inside])) <= step / 2 + 1e-12  # rounding, never more
    # Quantisation noise of a busy signal is step²/12 (an independent textbook value), ±5 %.
    rng = np.random.default_rng(0)
    z = rng.normal(0, 1.0, 200_000)
    assert np.var(digitise(spec, z) - z) == pytest.approx(step**2 / 12, rel=0.05)
    clipped = digitise(SensorSpec(range_g=0.01), 0.5 * np.sin(np.linspace(0, 60, 3000)))
    assert np.max(np.abs(clipped)) == pytest.approx(0.01 * 9.80665)
    assert "clipped" in sample_problem(clipped)
    # A live quantised channel (20 µg/√Hz on a 20-bit ±2 g ADC) does not read as clipped or stuck.
    live = at_rest(SensorSpec(20.0, range_g=2.0, adc_bits=20), 30.0)
    assert all(sample_problem(live[k : k + 250]) == "" for k in range(0, live.size, 250))


@pytest.mark.parametrize("ppm, rate", [(50.0, 1000.0), (-50.0, 1000.0), (0.0, 500.0), (200.0, 250.0)])
def test_clock_runs_at_its_ppm(ppm, rate):
    """A 7.3 Hz tone sampled by a clock fast by ppm reads (1 + ppm·1e-6) lower, and a pass of N
    world samples gives N·(rate/1000)·(1 + ppm·1e-6) sensor samples."""
    spec = SensorSpec(clock_ppm=ppm, sample_rate_hz=rate)
    n = 200_000
    t = np.arange(n) / FW
    clock = SampleClock(spec, FW)
    y = np.concatenate([clock.feed(np.sin(2 * np.pi * 7.3 * t[k : k + 250])) for k in range(0, n, 250)])
    assert abs(y.size - (n - 1) * rate / FW * (1 + ppm * 1e-6)) <= 1.0
    # The tone's frequency by a phase fit (an independent estimate, ≪ 1 ppm at this length).
    skip = round(0.5 * rate)  # the anti-alias filter's start-up
    k = np.arange(skip, y.size)
    z = y[skip:] * np.exp(-2j * np.pi * 7.3 * k / rate)
    phase = np.unwrap(
        np.angle(scipy.signal.sosfiltfilt(scipy.signal.butter(2, 1.0, fs=rate, output="sos"), z))
    )
    mid = slice(len(k) // 10, -len(k) // 10)
    slope = np.polyfit(k[mid] / rate, phase[mid], 1)[0]
    f_read = 7.3 + slope / (2 * np.pi)
    assert f_read == pytest.approx(7.3 / (1 + ppm * 1e-6), abs=7.3 * 2e-6)
    # Amplitude kept through the anti-alias filter and the interpolation (±1 %).
    assert np.max(np.abs(y[skip:])) == pytest.approx(1.0, abs=0.01)


def test_scenario_sensor_keys_are_checked_by_name():
    base = {"passes": [{"speed_kmh": 50.0}]}
    sc = Scenario.from_dict(
        {**base, "noise_density_ug": 25.0, "clock_ppm": {"S2": 50.0}, "range_g": 2, "adc_bits": 20}
    )
    assert sc.noise_in_density and sc.sensors["S2"].clock_ppm == 50.0 and sc.sensors["S1"].clock_ppm == 0.0
    assert Scenario.from_dict(sc.to_dict()).sensors == sc.sensors  # round trip
    for bad, match in [
        ({"snr": 10, "noise_density_ug": 3}, "give one of them"),
        ({"noise_density_ug": {"S1": 3}}, "noise_density_ug.S2: missing"),
        ({"noise_density_ug": 0}, "noise_density_ug.S1 = 0: must be positive"),
        ({"range_g": -1}, r"range_g.S1 = -1.0: must be in \[0, 1000\]"),
        ({"adc_bits": 12}, "adc_bits.S1 needs range_g"),
        ({"adc_bits": 12.5, "range_g": 2}, "adc_bits.S1 = 12.5"),
        ({"noise_density_ug": 1, "range_g": 2, "adc_bits": 12}, "adc_bits.S1 = 12: a step of"),
        ({"clock_ppm": {"S5": 1}}, "clock_ppm.S5: unknown sensor"),
        ({"sample_rate_hz": 50}, "sample_rate_hz.S1 = 50.0"),
    ]:
        with pytest.raises(ConfigError, match=match):
            Scenario.from_dict({**base, **bad})
