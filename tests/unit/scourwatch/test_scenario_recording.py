"""A recording scenario (``recording: BAG``, what ``scourwatch locate`` writes): its bag and keys
checked before anything starts; its sensors pass the recording's samples at its rate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bridge_model.config import ConfigError
from scourwatch.graph.nodes import node_commands
from scourwatch.graph.scenario import Scenario
from scourwatch.recordings.assemble import recording_of
from scourwatch.recordings.formats import read_channels
from scourwatch.recordings.to_bag import write_bag
from tests.support.recordings import write_csv

NAMES = ["S1", "S2", "S3", "S4"]


def _bag(folder: Path, rate: float = 200.0, names: list[str] = NAMES) -> Path:
    accel = 1e-3 * np.random.default_rng(2912).standard_normal((800, len(names)))
    path = write_csv(folder / "r.csv", np.arange(800) / rate, accel, names)
    rec = recording_of("csv", read_channels("csv", [path]), names, {})
    return write_bag(rec, folder / "bag").bag


def test_a_recording_scenario_runs_no_simulator(tmp_path: Path) -> None:
    bag = _bag(tmp_path)
    (tmp_path / "s.yaml").write_text("recording: bag\nbaseline_windows: 4\n")  # relative to the file
    sc = Scenario.from_yaml(tmp_path / "s.yaml")
    assert sc.stream and sc.recording is not None and sc.recording.bag == bag.resolve()
    assert sc.recording.rate_hz == 200.0 and sc.baseline_passes == 4
    cmds = dict(node_commands(tmp_path / "s.yaml", sc, None, None, {}))
    assert "scour_sim" not in cmds and "scour_replay" in cmds
    sensor = " ".join(cmds["scour_sensor_S2"])
    assert "input:=recorded" in sensor and "sample_rate_hz:=200.0" in sensor and "stream:=True" in sensor
    assert "noise_density_ug" not in sensor and "snr" not in sensor
    assert "stream:=True" in " ".join(cmds["scour_locator"])
    assert Scenario.from_dict(sc.to_dict()).recording == sc.recording


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("passes: []\n", "passes: a recording scenario takes only recording, bridge, baseline_windows"),
        ("noise_density_ug: 1\n", "noise_density_ug: a recording scenario takes only"),
        ("baseline_windows: 1\n", "baseline_windows"),
    ],
)
def test_a_recording_scenario_takes_only_its_keys(tmp_path: Path, extra: str, message: str) -> None:
    _bag(tmp_path)
    (tmp_path / "s.yaml").write_text("recording: bag\n" + extra)
    with pytest.raises(ConfigError, match=message):
        Scenario.from_yaml(tmp_path / "s.yaml")


def test_a_bag_without_every_sensor_or_at_too_low_a_rate_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such bag folder"):
        Scenario.from_dict({"recording": str(tmp_path / "nothing")})
    (tmp_path / "a").mkdir()
    _bag(tmp_path / "a", names=NAMES)
    with pytest.raises(ConfigError, match=r"sample_rate_hz = 50.0: must be in \[100, 20000\] Hz"):
        (tmp_path / "b").mkdir()
        Scenario.from_dict({"recording": str(_bag(tmp_path / "b", rate=50.0))})
    from scourwatch.recordings.channels import Channel, Segment

    c = Channel("S1", "x.csv", 200.0, "g", (Segment(0.0, np.zeros(100)),))
    rec = recording_of("csv", [c], ["S1"], {})
    three = write_bag(rec, tmp_path / "one").bag
    with pytest.raises(ConfigError, match=r"no samples on /bridge/raw/S2 \(sensor S2 of the bridge"):
        Scenario.from_dict({"recording": str(three)})


def test_an_imu_scenario_starts_sensors_on_the_drivers_topics_and_no_producer(tmp_path: Path) -> None:
    sc = Scenario.from_dict({"imu": {"rate_hz": 250, "topic": "/drv/{sensor}/imu", "axis": "y"}})
    assert sc.stream and sc.imu is not None and sc.baseline_passes == 20
    cmds = dict(node_commands(tmp_path / "s.yaml", sc, None, None, {}))
    assert not {"scour_sim", "scour_replay"} & set(cmds)
    sensor = " ".join(cmds["scour_sensor_S3"])
    for p in (
        "input:=imu",
        "input_topic:=/drv/S3/imu",
        "axis:=y",
        "sample_rate_hz:=250.0",
        "imu_qos:=sensor_data",
    ):
        assert p in sensor, sensor
    assert Scenario.from_dict(sc.to_dict()).imu == sc.imu


@pytest.mark.parametrize(
    ("imu", "message"),
    [
        ({}, "imu.rate_hz: the drivers' nominal sample rate"),
        ({"rate_hz": 200, "axis": "w"}, "imu.axis = 'w': choose x, y or z"),
        ({"rate_hz": 200, "qos": "fast"}, "imu.qos = 'fast'"),
        ({"rate_hz": 200, "speed": 3}, "imu.speed: unknown key"),
        ({"rate_hz": 50}, r"imu.rate_hz: sample_rate_hz = 50.0: must be in \[100, 20000\] Hz"),
        ({"rate_hz": 200, "topic": "imu/x"}, "imu.topic = 'imu/x': must be an absolute topic name"),
    ],
)
def test_an_imu_scenario_names_its_bad_field(imu: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        Scenario.from_dict({"imu": imu})
