"""What the importer refuses, each as one line naming the file, the channel and (where there is one)
the sample — through ``scourwatch import`` too: exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scourwatch.cli.main import main
from scourwatch.recordings import optional
from scourwatch.recordings.assemble import recording_of
from scourwatch.recordings.errors import RecordingError
from scourwatch.recordings.formats import read_channels
from tests.support.recordings import START, write_csv, write_mseed, write_tdms, write_uff

NAMES = ["S1", "S2", "S3", "S4"]
RATE = 200.0


def _accel(n: int = 400) -> np.ndarray:
    return 1e-3 * np.random.default_rng(2911).standard_normal((n, 4))


def _refused(fmt: str, paths: list[Path], *parts: str, units: str | None = None, mapping=None) -> str:
    with pytest.raises(RecordingError) as err:
        recording_of(fmt, read_channels(fmt, paths, units), NAMES, mapping or {})
    text = str(err.value)
    assert "\n" not in text
    for p in parts:
        assert p in text, (p, text)
    return text


def test_csv_with_a_change_of_rate(tmp_path: Path) -> None:
    t = np.arange(400) / RATE
    t[250:] = t[249] + (np.arange(1, 151)) / 400.0  # 400 Hz from sample 250 on
    path = write_csv(tmp_path / "mixed.csv", t, _accel(), NAMES)
    _refused("csv", [path], "mixed.csv", "time column 't'", "sample 250", "mixed rates")


def test_channels_of_different_rates(tmp_path: Path) -> None:
    from nptdms import ChannelObject, TdmsWriter

    path = tmp_path / "rates.tdms"
    a = _accel()
    with TdmsWriter(str(path)) as w:
        w.write_segment(
            [
                ChannelObject("g", n, a[:, j], {"wf_increment": 1 / (RATE if n != "S3" else 100.0)})
                for j, n in enumerate(NAMES)
            ]
        )
    _refused("tdms", [path], "rates.tdms", "'S3'", "100 Hz", "200 Hz", "mixed rates", units="g")


def test_mseed_traces_of_one_channel_at_two_rates(tmp_path: Path) -> None:
    from obspy import Stream, Trace, UTCDateTime

    a = _accel()
    tr = [Trace(a[:200, 0].copy(), {"station": "S1", "sampling_rate": RATE, "starttime": UTCDateTime(START)})]
    tr.append(Trace(a[:200, 0].copy(), {"station": "S1", "sampling_rate": 100.0,
                                        "starttime": UTCDateTime(START) + 1.0}))  # fmt: skip
    path = tmp_path / "two.mseed"
    Stream(tr).write(str(path), format="MSEED", encoding="FLOAT64")
    _refused("mseed", [path], "two.mseed", "'.S1..'", "trace 1", "sample 200", "mixed rates", units="g")


@pytest.mark.parametrize("fmt", ["csv", "mseed", "uff", "tdms"])
def test_a_nan_sample(fmt: str, tmp_path: Path) -> None:
    a = _accel()
    a[123, 2] = np.nan
    t = np.arange(a.shape[0]) / RATE
    path = {
        "csv": lambda: write_csv(tmp_path / "nan.csv", t, a, NAMES),
        "mseed": lambda: write_mseed(tmp_path / "nan.mseed", RATE, a, NAMES),
        "uff": lambda: _uff_with_nan(tmp_path / "nan.uff", a),
        "tdms": lambda: write_tdms(tmp_path / "nan.tdms", RATE, a, NAMES),
    }[fmt]()
    when = "2026-03-01T12:00:00.615000Z" if fmt in ("mseed", "tdms") else "t = 0.615000 s"
    _refused(fmt, [path], path.name, "S3", "sample 123", when, "is nan", units="m/s2")


def _uff_with_nan(path: Path, a: np.ndarray) -> Path:
    """pyuff's writer turns NaN into 0 (``np.nan_to_num``): write a marker, then put the NaN's bytes
    where it is, as another writer of binary UFF 58 would have left them."""
    import struct

    marked = a.copy()
    marked[123, 2] = 12345.678
    write_uff(path, RATE, marked, NAMES)
    data = path.read_bytes()
    mark = struct.pack("<d", 12345.678)
    assert data.count(mark) == 1
    path.write_bytes(data.replace(mark, struct.pack("<d", float("nan"))))
    return path


def test_an_unmapped_channel(tmp_path: Path) -> None:
    path = write_csv(tmp_path / "extra.csv", np.arange(400) / RATE, _accel(), ["S1", "S2", "S3", "wind"])
    _refused("csv", [path], "extra.csv", "channel 'wind'", "--map wind=SENSOR")


def test_a_missing_channel(tmp_path: Path) -> None:
    path = write_csv(tmp_path / "three.csv", np.arange(400) / RATE, _accel()[:, :3], ["S1", "S2", "S3"])
    _refused("csv", [path], "no channel for sensor S4", "S1 ← S1")


def test_a_map_naming_a_channel_the_files_lack(tmp_path: Path) -> None:
    path = write_csv(tmp_path / "m.csv", np.arange(400) / RATE, _accel(), NAMES)
    _refused("csv", [path], "--map ch9=S1", "no channel 'ch9'", mapping={"ch9": "S1"})
    _refused("csv", [path], "--map S1=S9", "S9 is not a sensor", mapping={"S1": "S9"})


def test_unknown_units(tmp_path: Path) -> None:
    path = write_csv(tmp_path / "u.csv", np.arange(400) / RATE, _accel(), NAMES, unit="furlong/s2")
    _refused("csv", [path], "u.csv", "channel 'S1'", "unknown units 'furlong/s2'")
    tdms = write_tdms(tmp_path / "u.tdms", RATE, _accel(), NAMES, unit="V")
    _refused("tdms", [tdms], "u.tdms", "'accel/S1'", "unknown units 'V'")
    _refused("mseed", [write_mseed(tmp_path / "n.mseed", RATE, _accel(), NAMES)], "n.mseed", "--units")


def test_overlapping_mseed_traces(tmp_path: Path) -> None:
    from obspy import Stream, Trace, UTCDateTime

    a = _accel()
    h = {"station": "S2", "sampling_rate": RATE}
    tr = [Trace(a[:200, 1].copy(), {**h, "starttime": UTCDateTime(START)}),
          Trace(a[150:, 1].copy(), {**h, "starttime": UTCDateTime(START) + 150 / RATE})]  # fmt: skip
    path = tmp_path / "overlap.mseed"
    Stream(tr).write(str(path), format="MSEED", encoding="FLOAT64")
    _refused("mseed", [path], "overlap.mseed", "'.S2..'", "trace 1", "sample 200", "overlaps", units="g")


def test_no_time_base(tmp_path: Path) -> None:
    path = tmp_path / "no_t.csv"
    np.savetxt(path, _accel(), delimiter=",", header="S1,S2,S3,S4", comments="")
    _refused("csv", [path], "no_t.csv", "no time column")
    from nptdms import ChannelObject, TdmsWriter

    tdms = tmp_path / "no_inc.tdms"
    with TdmsWriter(str(tdms)) as w:
        w.write_segment([ChannelObject("g", n, _accel()[:, 0], {"unit_string": "g"}) for n in NAMES])
    _refused("tdms", [tdms], "no_inc.tdms", "'g/S1'", "no time base (wf_increment")


def test_time_that_goes_back(tmp_path: Path) -> None:
    t = np.arange(400) / RATE
    t[300] = t[299]
    path = write_csv(tmp_path / "rep.csv", t, _accel(), NAMES)
    _refused("csv", [path], "rep.csv", "sample 300", "time repeats")


def test_the_command_says_one_line_and_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = _accel()
    a[7, 0] = np.inf
    path = write_csv(tmp_path / "inf.csv", np.arange(400) / RATE, a, NAMES)
    assert main(["import", "csv", str(path), "--out", str(tmp_path / "bag")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("scourwatch: error: ") and "inf.csv: channel 'S1': sample 7" in err[-1]
    assert not (tmp_path / "bag").exists()  # nothing written
    assert main(["import", "csv", str(tmp_path / "none.csv"), "--out", str(tmp_path / "b")]) == 2
    assert "none.csv: no such file" in capsys.readouterr().err
    assert main(["import", "csv", str(path), "--out", "b", "--map", "oops"]) == 2
    assert "--map oops: expected CHANNEL=SENSOR" in capsys.readouterr().err


def test_a_missing_library_is_named_with_its_install_command(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_module(name: str) -> None:
        raise ImportError(name)

    monkeypatch.setattr(optional.importlib, "import_module", no_module)
    with pytest.raises(RecordingError, match=r"reading TDMS needs npTDMS: pip install -e '\.\[import\]'"):
        optional.need("nptdms", "TDMS")


@pytest.mark.parametrize("fmt", ["mseed", "uff", "tdms"])
def test_a_corrupt_file_is_one_line(fmt: str, tmp_path: Path) -> None:
    path = tmp_path / f"junk.{fmt}"
    path.write_bytes(np.random.default_rng(2913).bytes(4096))
    with pytest.raises(RecordingError) as err:
        read_channels(fmt, [path], "g")
    assert "junk." in str(err.value) and "\n" not in str(err.value)
