"""Each format's reader gives back the samples an outside writer (numpy, obspy, pyuff, npTDMS) put
in, on the recording's own time base; the bag holds them as the simulator's raw topics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scourwatch.recordings.assemble import recording_of
from scourwatch.recordings.formats import read_channels
from scourwatch.recordings.to_bag import read_description, write_bag
from tests.support.bags import rosbags_messages
from tests.support.recordings import START, write_csv, write_mseed, write_tdms, write_uff

NAMES = ["S1", "S2", "S3", "S4"]
RATE = 200.0


@pytest.fixture(scope="module")
def samples() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(2910)
    accel = 1e-3 * rng.standard_normal((1234, 4))
    return np.arange(accel.shape[0]) / RATE, accel


def _write(fmt: str, folder: Path, t: np.ndarray, accel: np.ndarray) -> Path:
    if fmt == "csv":
        return write_csv(folder / "rec.csv", t, accel, NAMES)
    if fmt == "mseed":
        return write_mseed(folder / "rec.mseed", RATE, accel, NAMES)
    if fmt == "uff":
        return write_uff(folder / "rec.uff", RATE, accel, NAMES)
    return write_tdms(folder / "rec.tdms", RATE, accel, NAMES)


@pytest.mark.parametrize("fmt", ["csv", "mseed", "uff", "tdms"])
def test_every_format_gives_back_the_samples_written(fmt: str, samples: tuple, tmp_path: Path) -> None:
    t, accel = samples
    units = "m/s2" if fmt == "mseed" else None  # miniSEED carries no units: the user says
    rec = recording_of(fmt, read_channels(fmt, [_write(fmt, tmp_path, t, accel)], units), NAMES, {})
    assert rec.rate_hz == RATE
    assert [c.name.split(".")[1] if fmt == "mseed" else c.name for c in rec.channels.values()] == NAMES
    for j, s in enumerate(NAMES):
        ((first, values),) = rec.pieces[s]
        assert first == 0
        np.testing.assert_array_equal(values, accel[:, j])  # float64 all the way: the same bits
    dated = fmt in ("mseed", "tdms")
    assert rec.absolute == dated
    if dated:
        assert rec.t0_s == np.datetime64(START, "s").astype(int)


def test_the_bag_holds_the_raw_topics_as_the_simulator_publishes_them(samples: tuple, tmp_path: Path) -> None:
    t, accel = samples
    rec = recording_of("tdms", read_channels("tdms", [_write("tdms", tmp_path, t, accel)]), NAMES, {})
    written = write_bag(rec, tmp_path / "bag")
    msgs = rosbags_messages(written.bag)  # the independent reader
    raw = {s: [m for topic, m in msgs if topic == f"/bridge/raw/{s}"] for s in NAMES}
    n = round(0.25 * RATE)
    for j, s in enumerate(NAMES):
        blocks = raw[s]
        assert [b.first_index for b in blocks] == list(range(0, accel.shape[0], n))
        np.testing.assert_array_equal(np.concatenate([b.accel for b in blocks]), accel[:, j])
        assert {b.sample_rate_hz for b in blocks} == {RATE} and {b.pass_id for b in blocks} == {0}
        b = blocks[3]
        stamp = b.header.stamp.sec + b.header.stamp.nanosec * 1e-9
        assert stamp == pytest.approx(rec.t0_s + 3 * n / RATE, abs=1e-6)
    clocks = [m for topic, m in msgs if topic == "/clock"]
    assert len(clocks) == len(raw["S1"])
    d = read_description(written.bag)
    assert d is not None
    assert d["rate_hz"] == RATE and d["channels"] == dict(zip(NAMES, NAMES, strict=True))
    assert d["start"].startswith("2026-03-01T12:00:00") and d["format"] == "tdms"
    assert d["duration_s"] == pytest.approx(accel.shape[0] / RATE)


def test_units_are_converted(samples: tuple, tmp_path: Path) -> None:
    t, accel = samples
    rec = recording_of(
        "csv", read_channels("csv", [write_csv(tmp_path / "g.csv", t, accel, NAMES, "g")]), NAMES, {}
    )
    np.testing.assert_allclose(rec.pieces["S2"][0][1], accel[:, 1] * 9.80665, rtol=1e-15)
    mg = recording_of(
        "csv", read_channels("csv", [write_csv(tmp_path / "m.csv", t, accel, NAMES)], "mg"), NAMES, {}
    )
    np.testing.assert_allclose(mg.pieces["S2"][0][1], accel[:, 1] * 9.80665e-3, rtol=1e-15)


def test_iso_stamps_give_a_dated_recording(tmp_path: Path) -> None:
    stamps = np.datetime64(START) + (np.arange(400) * 5).astype("timedelta64[ms]")
    rows = "\n".join(f"{s}Z,{v:.6f}" for s, v in zip(stamps.astype(str), np.sin(np.arange(400)), strict=True))
    path = tmp_path / "iso.csv"
    path.write_text("time,S1 [g]\n" + rows + "\n")
    (ch,) = read_channels("csv", [path])
    assert ch.rate_hz == 200.0 and ch.absolute
    assert ch.segments[0].start_s == np.datetime64(START, "s").astype(int)


def test_a_gap_is_named_and_kept_as_a_jump_in_the_sample_index(samples: tuple, tmp_path: Path) -> None:
    from obspy import Stream, Trace, UTCDateTime

    _t, accel = samples
    start = UTCDateTime(START)
    traces = []
    for n in NAMES:
        for a, b in ((0, 500), (540, 1234)):  # 40 samples (0.2 s) missing on every channel
            h = {"station": n, "channel": "HNX", "sampling_rate": RATE, "starttime": start + a / RATE}
            traces.append(Trace(np.ascontiguousarray(accel[a:b, 0]), header=h))
    path = tmp_path / "gap.mseed"
    Stream(traces).write(str(path), format="MSEED", encoding="FLOAT64")
    rec = recording_of("mseed", read_channels("mseed", [path], "m/s2"), NAMES, {})
    assert [first for first, _ in rec.pieces["S3"]] == [0, 540]
    assert any("gap of 40 samples (0.200 s)" in n for n in rec.notes)
    msgs = rosbags_messages(write_bag(rec, tmp_path / "bag").bag)
    firsts = [m.first_index for topic, m in msgs if topic == "/bridge/raw/S3"]
    assert 540 in firsts and all(not 500 <= f < 540 for f in firsts)


def test_channels_map_by_name_or_by_map(samples: tuple, tmp_path: Path) -> None:
    t, accel = samples
    path = write_csv(tmp_path / "m.csv", t, accel, ["a", "S2", "c", "d"])
    rec = recording_of("csv", read_channels("csv", [path]), NAMES, {"a": "S1", "c": "S3", "d": "S4"})
    assert {s: c.name for s, c in rec.channels.items()} == {"S1": "a", "S2": "S2", "S3": "c", "S4": "d"}


def test_a_recording_cut_into_files_is_one_recording(samples: tuple, tmp_path: Path) -> None:
    t, accel = samples
    a = write_csv(tmp_path / "a.csv", t[:600], accel[:600], NAMES)
    b = write_csv(tmp_path / "b.csv", t[600:], accel[600:], NAMES)
    rec = recording_of("csv", read_channels("csv", [b, a]), NAMES, {})
    ((_first, values),) = rec.pieces["S4"]
    np.testing.assert_array_equal(values, accel[:, 3])
