"""A driver's Imu samples placed by their stamps (sensor_nodes.imu): a clean driver's samples come
out whole, on the grid, in aligned blocks; what a bad driver does is named and never raises."""

from __future__ import annotations

import numpy as np
import pytest

from sensor_nodes.imu import ImuPlacer, acceleration_of

RATE = 200.0


def _feed(placer: ImuPlacer, stamps: np.ndarray, values: np.ndarray) -> list:
    out = []
    for t, v in zip(stamps, values, strict=True):
        out += placer.feed(float(t), float(v))
    return out + placer.flush()


def test_a_clean_driver_gives_its_samples_whole_in_grid_aligned_blocks() -> None:
    values = np.random.default_rng(2914).standard_normal(1003)
    stamps = 1_772_366_400.0 + np.arange(values.size) / RATE  # a dated driver
    p = ImuPlacer(RATE, 50)
    blocks = _feed(p, stamps, values)
    assert [b.first_index for b in blocks] == list(range(0, 1003, 50))
    np.testing.assert_array_equal(np.concatenate([b.samples for b in blocks]), values)
    assert blocks[3].stamp_s == pytest.approx(stamps[150], abs=1e-9)
    assert p.problems == [] and p.measured_hz == pytest.approx(RATE, rel=1e-9)


def test_stamps_that_repeat_or_go_back_are_dropped_and_named() -> None:
    stamps = np.arange(600) / RATE
    stamps[200] = stamps[199]  # repeated
    stamps[400] = stamps[399] - 0.1  # back
    p = ImuPlacer(RATE, 50)
    blocks = _feed(p, stamps, np.arange(600.0))
    got = np.concatenate([b.samples for b in blocks])
    assert 200.0 not in got and 400.0 not in got and got.size == 598
    assert any("repeats: sample dropped" in t for t in p.problems), p.problems
    assert any("goes back 0.100000 s" in t for t in p.problems), p.problems
    assert p.counts["repeat"] == 1 and p.counts["back"] == 1


def test_missing_samples_are_a_gap_never_filled() -> None:
    stamps = np.delete(np.arange(500) / RATE, range(100, 130))
    p = ImuPlacer(RATE, 50)
    blocks = _feed(p, stamps, stamps)
    firsts = [(b.first_index, b.samples.size) for b in blocks]
    assert (50, 50) in firsts and (130, 20) in firsts  # the gap ends a block; nothing fills it
    assert any("gap of 30 samples (0.150 s)" in t for t in p.problems), p.problems


@pytest.mark.parametrize("drift", [0.02, -0.02])
def test_a_rate_drift_beyond_the_tolerance_is_named(drift: float) -> None:
    stamps = np.arange(2000) / (RATE * (1 + drift))
    p = ImuPlacer(RATE, 50, tolerance=0.01)
    _feed(p, stamps, np.zeros(stamps.size))
    said = [t for t in p.problems if t.startswith("driver rate")]
    assert said and f"{100 * drift:+.2f} % off the nominal 200 Hz" in said[0], p.problems
    assert p.measured_hz == pytest.approx(RATE * (1 + drift), rel=1e-6)


def test_a_drift_within_the_tolerance_is_not() -> None:
    p = ImuPlacer(RATE, 50, tolerance=0.01)
    _feed(p, np.arange(2000) / (RATE * 1.005), np.zeros(2000))
    assert not [t for t in p.problems if t.startswith("driver rate")]


def test_jittered_and_non_finite_stamps() -> None:
    stamps = np.arange(300) / RATE
    stamps[100] += 0.4 / RATE  # 0.4 of a sample late: named, placed at the nearest
    stamps[200] = np.nan
    p = ImuPlacer(RATE, 50)
    blocks = _feed(p, stamps, np.arange(300.0))
    assert sum(b.samples.size for b in blocks) == 299
    assert any("off the 200 Hz grid" in t for t in p.problems) and any("nan" in t for t in p.problems)


def test_a_driver_without_acceleration_says_so_in_its_covariance() -> None:
    class V:
        x, y, z = 1.0, 2.0, 3.0

    assert acceleration_of(V(), [-1.0] + [0.0] * 8, "x") is None
    assert acceleration_of(V(), [0.0] * 9, "y") == 2.0  # all zeros: covariance unknown, data good
    with pytest.raises(ValueError, match="must be positive"):
        ImuPlacer(0.0, 50)
