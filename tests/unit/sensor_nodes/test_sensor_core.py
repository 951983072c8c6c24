"""Sensor-node cores: SNR-calibrated noise and departure detection from the sensor's own signal."""

import numpy as np
import pytest

from msgs_schema import contract
from scour_sim_node.config import PassSpec
from scour_sim_node.reference import reference_power
from scour_sim_node.vbi import Pass
from sensor_nodes.departure import DepartureDetector, detect_departure
from sensor_nodes.noise import REFERENCE_POWER_M2S4, noise_sigma
from sensor_nodes.physics import SensorNoise, SensorSpec

SENSORS = ("S1", "S2", "S3", "S4")


class NoiseSource:
    """White noise of σ set by an SNR, as the sensor node draws it."""

    def __init__(self, sigma: float, seed: int) -> None:
        self.noise = SensorNoise(SensorSpec(), seed, sigma)

    def add(self, x: np.ndarray) -> np.ndarray:
        return x + self.noise.draw(len(x))


def test_noise_has_the_set_snr_and_is_seeded():
    power = reference_power()
    assert set(power) == set(SENSORS) and all(p > 0 for p in power.values())
    sigma = noise_sigma(10.0, power["S2"])
    n = NoiseSource(sigma, seed=4).add(np.zeros(200_000))
    assert power["S2"] / np.mean(n**2) == pytest.approx(10.0, rel=0.02)
    again = NoiseSource(sigma, seed=4)
    split = np.concatenate([again.add(np.zeros(150_000)), again.add(np.zeros(50_000))])
    assert np.array_equal(split, n)  # block size does not change the draw
    with pytest.raises(ValueError, match="snr"):
        noise_sigma(0.0, 1.0)


def test_committed_reference_power_is_the_simulated_one():
    """A sensor started by hand takes the committed table; it must be what the world computes."""
    power = reference_power()
    for s in SENSORS:
        assert REFERENCE_POWER_M2S4[s] == pytest.approx(power[s], rel=1e-9)


@pytest.fixture(scope="module")
def passes():
    out = {}
    for speed in (30.0, 60.0, 100.0):
        for road in "ABC":
            out[(speed, road)] = Pass(
                PassSpec(speed_kmh=speed, road_class=road, seed=int(speed) + ord(road))
            ).run()
    return out


def test_departure_error_grid(passes):
    """Speeds 30/60/100, roads A–C, SNR 20/10/5, every sensor: within 0.25 s, never > 0.05 s early."""
    power = reference_power()
    errors = []
    for (speed, road), r in passes.items():
        for snr in (20.0, 10.0, 5.0):
            for j, s in enumerate(SENSORS):
                x = NoiseSource(noise_sigma(snr, power[s]), seed=j + int(speed)).add(r.accel[:, j])
                ev = detect_departure(x, 1000.0)
                assert ev is not None, (speed, road, snr, s)
                errors.append(ev.sample_index / 1000.0 - r.departure_time)
                assert 0.0 <= ev.confidence <= 1.0
    errors = np.array(errors)
    assert errors.size == 3 * 3 * 3 * 4
    assert errors.min() >= -0.05 and np.abs(errors).max() <= 0.25, (errors.min(), errors.max())


def test_departure_streaming_equals_batch_and_checks_input(passes):
    r = passes[(60.0, "B")]
    x = NoiseSource(1e-4, seed=1).add(r.accel[:, 2])
    batch = detect_departure(x, 1000.0)
    d = DepartureDetector(1000.0)
    events = [d.feed(x[i : i + 137], i) for i in range(0, x.size, 137)]
    hits = [e for e in events if e is not None]
    assert len(hits) == 1 and hits[0] == batch
    d = DepartureDetector(1000.0)
    d.feed(x[:100], 0)
    with pytest.raises(ValueError, match="gap"):
        d.feed(x[200:300], 200)
    with pytest.raises(ValueError, match="non-finite"):
        DepartureDetector(1000.0).feed(np.array([0.0, np.nan]), 0)


def test_a_stuck_channel_is_not_taken_for_the_departure(passes):
    """Issue 18 (soak seed 23): S2 stuck while the truck was on the deck looked like the end of
    forcing, and the window was cut with the truck still on it (M5, M6 −2.9 %). A stuck or
    clipped stretch before the departure stops that sensor's detection instead."""
    r = passes[(60.0, "B")]
    x = NoiseSource(1e-4, seed=1).add(r.accel[:, 1])
    i_stuck = round((r.departure_time - 1.5) * 1000)
    x[i_stuck : i_stuck + 1500] = x[i_stuck]
    with pytest.raises(ValueError, match="stuck channel"):
        detect_departure(x, 1000.0)
    clean = NoiseSource(1e-4, seed=1).add(r.accel[:, 1])
    assert detect_departure(clean, 1000.0) is not None


def test_no_vehicle_no_departure():
    x = NoiseSource(1e-3, seed=2).add(np.zeros(60_000))
    assert detect_departure(x, 1000.0) is None


def test_contract_names_every_topic_once():
    topics = contract.all_topics()
    names = [t.name for t in topics]
    assert len(names) == len(set(names))
    assert "/bridge/sensor/S3/departure" in names and "/scour/alerts" in names
    assert (
        contract.raw("S1").qos.reliability == "reliable"
        and contract.ALERTS.qos.durability == "transient_local"
    )
