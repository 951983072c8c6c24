"""Issue 15: loud episodes per sensor, deck events and free-vibration windows from a stream's signals."""

from __future__ import annotations

import numpy as np
import pytest

from locator_node.occupancy import WINDOW_S, deck_events, score, windows
from msgs_schema.records import Episode
from sensor_nodes.impulses import ImpulseConfig, ImpulseTracker

FS = 1000.0


def _bursts(n: int, times_s: list[float], amplitude: float, seed: int) -> np.ndarray:
    """White noise σ = 1 with 120 Hz rings (20 ms decay) of ``amplitude`` at ``times_s``."""
    x = np.random.default_rng(seed).standard_normal(n)
    t = np.arange(400) / FS
    ring = amplitude * np.sin(2 * np.pi * 120 * t) * np.exp(-t / 0.02)
    for t0 in times_s:
        i = int(t0 * FS)
        x[i : i + ring.size] += ring
    return x


def _feed(x: np.ndarray, block: int, config: ImpulseConfig | None = None) -> list[Episode]:
    tr = ImpulseTracker(FS, config)
    out: list[Episode] = []
    for i in range(0, x.size, block):
        out += tr.feed(x[i : i + block], i)
    return out


def test_episodes_are_found_dated_and_independent_of_the_block_size() -> None:
    times = [10.0, 20.0, 20.3, 35.0, 50.0]  # 20.0 and 20.3 are two: 0.3 s apart, the gap is 0.15 s
    x = _bursts(60_000, times, 40.0, seed=1)
    eps = _feed(x, 250)
    assert [round(e.start_index / FS, 2) for e in eps] == times
    for e in eps:
        assert e.head_peak > 25.0 and e.tail_peak == pytest.approx(e.head_peak)
        # the ring (40 σ, 20 ms decay) falls below max(k, 10 % of its peak) = 6 σ after ≈ 38 ms
        assert 0.025 <= (e.date_index - e.start_index) / FS <= 0.06
    # Any block size, the same episodes.
    assert _feed(x, 37) == eps == _feed(x, 4096)
    # Noise alone: nothing (P(|x| > 6σ) ≈ 2e-9 a sample).
    assert _feed(np.random.default_rng(2).standard_normal(60_000), 250) == []
    # Two rings closer than the gap are one episode.
    close = _feed(_bursts(30_000, [10.0, 10.1], 40.0, seed=3), 250)
    assert len(close) == 1 and close[0].end_index / FS > 10.1


def test_the_noise_floor_is_learnt_under_traffic() -> None:
    # Loud 40 % of the time (a ring every 0.25 s for 4 s in every 10 s): the floor still reads the noise.
    times = [t + k * 0.25 for t in np.arange(5.0, 115.0, 10.0) for k in range(16)]
    x = _bursts(120_000, times, 40.0, seed=4)
    tr = ImpulseTracker(FS)
    for i in range(0, x.size, 250):
        tr.feed(x[i : i + 250], i)
    hp_noise = 0.97  # a 4th-order 40 Hz high-pass keeps 96 % of unit white noise's power at 1 kHz
    assert tr.sigma == pytest.approx(hp_noise, rel=0.1)
    with pytest.raises(ValueError, match="expected 120000"):
        tr.feed(x[:10], 5)


def _ep(start_s: float, end_s: float, head: float, tail: float) -> Episode:
    return Episode(int(start_s * FS), int(end_s * FS), int(end_s * FS), head, tail)


def test_deck_events_tell_arrivals_from_departures_by_the_deck_end_that_rings() -> None:
    episodes = {
        # a car enters (S1 rings), crosses quietly, leaves (S3 rings); then a truck: loud throughout
        "S1": [_ep(10.0, 10.2, 20, 20), _ep(13.5, 13.6, 7, 7), _ep(40.0, 43.0, 120, 25)],
        "S3": [_ep(10.0, 10.1, 7, 7), _ep(13.4, 13.6, 18, 18), _ep(40.0, 43.1, 30, 130)],
    }
    ev = deck_events(episodes, FS, "S1", "S3")
    assert [(e.arrives, e.departs) for e in ev] == [(True, False), (False, True), (True, True)]
    assert ev[1].date_s == pytest.approx(13.6) and ev[2].date_s == pytest.approx(43.1)
    wins = windows(ev, 100.0)
    used = {(w.mode, round(w.start_s, 1)) for w in wins if w.used}
    # After the car: M1's 16 s would reach the truck at 40 s: M1 used; after the truck, all used.
    assert ("M1", 13.6) in used and ("M4", 43.1) in used and ("M1", 43.1) in used
    cut = windows(ev, 100.0, {"M1": 30.0})
    assert [(w.used, w.cut_at_s) for w in cut] == [(False, 40.0), (True, None)]
    with pytest.raises(ValueError, match="no episodes from S3"):
        deck_events({"S1": []}, FS, "S1", "S3")
    # Scored against the truth: both departures found, no used window entered by a vehicle.
    sc = score(ev, wins, [(10.0, 13.55), (40.0, 43.05)])
    assert (sc.empty_departures, sc.found, sc.windows_entered) == (2, 2, 0)
    assert sc.windows_used == dict.fromkeys(WINDOW_S, 2)


@pytest.fixture(scope="module")
def noisy_stream() -> tuple[object, dict[str, np.ndarray]]:
    """Four minutes of mixed traffic (300 vehicles/h) through the stream kernel, each sensor at
    1 µg/√Hz."""
    from scour_sim_node.config import SimulationConfig
    from scour_sim_node.road import generate_profile
    from scour_sim_node.stream import Stream
    from scour_sim_node.traffic import TrafficConfig, vehicles
    from sensor_nodes.physics import SensorNoise, SensorSpec

    traffic = TrafficConfig(duration_s=240.0, vehicles_per_hour=(300.0,), seed=11)
    sim = SimulationConfig(approach_m=20.0)
    stream = Stream(
        vehicles(traffic), 240.0, generate_profile("A", -60, 200, np.random.default_rng(11)), sim=sim
    )
    run = stream.run()
    spec = SensorSpec(noise_density_ug=1.0)
    noisy = {
        name: run.accel[:, k] + SensorNoise(spec, seed=100 + k).draw(run.accel.shape[0])
        for k, name in enumerate(("S1", "S2", "S3", "S4"))
    }
    return stream, noisy


def test_a_simulated_stream_read_through_noisy_sensors(noisy_stream) -> None:
    """The departures that leave the deck empty are found within 0.3 s, and no used window is one
    a vehicle entered (against the stream's truth)."""
    stream, noisy = noisy_stream
    episodes = {name: _feed(x, 250) for name, x in noisy.items()}
    events = deck_events(episodes, FS, "S1", "S3")
    wins = windows(events, 240.0)
    truth = [(float(t["enters_s"]), float(t["leaves_s"])) for t in stream.truth()]
    sc = score(events, wins, truth)
    assert len(truth) >= 15 and sc.empty_departures >= 10
    assert sc.found >= sc.empty_departures - 1, sc
    assert max(abs(e) for e in sc.errors_s) <= 0.3
    assert sc.windows_entered == 0 and sc.windows_used.get("M4", 0) >= sc.empty_departures // 2


def test_live_windows_equal_the_whole_records_and_carry_their_samples(noisy_stream) -> None:
    """``locator_node.stream.StreamWindows`` fed block by block, as the locator is, hands out
    exactly the windows the whole record gives (used and cut, per mode) that have ended, each once;
    a used one carries every sensor's samples over its span, a cut one none."""
    from locator_node.stream import StreamWindows

    _, noisy = noisy_stream
    live = StreamWindows(("S1", "S2", "S3", "S4"))
    trackers = {name: ImpulseTracker(FS) for name in noisy}
    got = []
    n = next(iter(noisy.values())).size
    for i in range(0, n, 250):
        for name, x in noisy.items():
            live.add_block(name, i, x[i : i + 250], FS)
            eps = trackers[name].feed(x[i : i + 250], i)
            live.add_episodes(name, trackers[name].through_index, eps, FS)
        got += live.take(("S1", "S2", "S3", "S4"))
    keys = [(w.mode, w.start_index, w.used) for w in got]
    assert len(keys) == len(set(keys))
    told = live.told_s(("S1", "S2", "S3", "S4"))
    whole = windows(deck_events({k: _feed(x, 250) for k, x in noisy.items()}, FS, "S1", "S3"), told)
    final = {(w.mode, round(w.start_s * FS), w.used) for w in whole if w.used or w.cut_at_s < told}
    assert set(keys) == final and sum(w.used for w in got) >= 20
    for w in got:
        if w.used:
            assert set(w.samples) == set(noisy) and not w.problems, (w.mode, w.start_index, w.problems)
            for name, x in w.samples.items():
                np.testing.assert_array_equal(x, noisy[name][w.start_index : w.start_index + w.n])
        else:
            assert not w.samples and w.cut_at_s is not None
    assert live.used == {m: sum(1 for k in keys if k[0] == m and k[2]) for m in WINDOW_S}
    # What it keeps is bounded: only the last seconds of samples, whatever the stream's length.
    kept = max(sum(b.size for b in buf.blocks.values()) for buf in live.buffers.values())
    assert kept <= 60 * FS


def test_a_local_mode_the_m1_window_missed_comes_from_its_latest_local_window() -> None:
    """Only a missing or invalid local mode is filled, and only from a fresh enough local window."""
    from locator_node.identify import ModalEstimate
    from locator_node.locate import PLAN
    from locator_node.stream import LOCAL_FRESH_S, fill_from_recent

    plan = list(PLAN)
    est = {m.mode: ModalEstimate(1.0 + k, 0.02, 0.9, "pencil") for k, m in enumerate(plan)}
    m4 = next(m for m in plan if m.mode == "M4")
    m6 = next(m for m in plan if m.mode == "M6")
    old = 100.0 - LOCAL_FRESH_S - 50.0
    recent = {
        ("M4", m4.sensor): (100.0, ModalEstimate(14.0, 0.03, 0.8, "pencil")),
        ("M6", m6.sensor): (old, ModalEstimate(16.0, 0.03, 0.8, "pencil")),
    }
    found = [None if m.mode in ("M4", "M6") else est[m.mode] for m in plan]
    out, filled = fill_from_recent(plan, found, recent, 110.0)
    assert filled == [f"M4@{m4.sensor}"]  # M6's local window is too old to stand in
    assert out[plan.index(m4)].frequency_hz == 14.0 and out[plan.index(m6)] is None
    assert [e for m, e in zip(plan, out, strict=True) if m.mode not in ("M4", "M6")] == [
        est[m.mode] for m in plan if m.mode not in ("M4", "M6")
    ]
    # A found, valid M4 is kept; a window before the local one is not filled from its future.
    assert fill_from_recent(plan, [est[m.mode] for m in plan], recent, 110.0)[1] == []
    assert fill_from_recent(plan, found, recent, 90.0)[1] == []
