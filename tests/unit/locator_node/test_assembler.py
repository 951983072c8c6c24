"""The locator's pass assembler without ROS: when a pass's window may start, and what it holds."""

import numpy as np

from locator_node.assembler import PassAssembler

FS = 1000.0
SENSORS = ("S1", "S2", "S3", "S4")


def feed(a, sensor, pass_id, first, n, departure=None, t0=0.0):
    """A block of ``n`` samples of a decaying sinusoid (no fault a window would refuse)."""
    k = np.arange(first, first + n)
    x = np.exp(-k / 20_000) * np.sin(2 * np.pi * 3.1 * k / FS) + 1e-3 * np.cos(k)
    return a.add_block(sensor, pass_id, first, x, t0 + first / FS, FS, departure, now=0.0)


def assembler(window_s=2.0, grace_s=1.0):
    return PassAssembler(SENSORS, window_s, grace_s, stuck_samples=50)


def test_every_departure_in_gives_the_window_without_waiting_for_the_grace():
    a = assembler()
    for s, d in zip(SENSORS, (4000, 4010, 4020, 4030), strict=True):
        assert feed(a, s, 0, 0, 6100, departure=(d, d + 900)) == []  # waiting would need 6900
    (w,) = a.ready(0, list(SENSORS), {})
    assert (w.pass_id, w.start, w.n, w.problems, w.unusable) == (0, 4015, 2000, [], "")
    assert sorted(w.windows) == list(SENSORS) and all(x.size == 2000 for x in w.windows.values())
    assert a.ready(0, list(SENSORS), {}) == []  # decided once


def test_a_window_waits_for_the_data_to_cover_it():
    a = assembler()
    for s in SENSORS:
        feed(a, s, 0, 0, 5000, departure=(4000, 4100))
    assert a.ready(0, list(SENSORS), {}) == []  # 4000 + 2000 > 5000 samples in
    for s in SENSORS:
        feed(a, s, 0, 5000, 1000)
    assert [w.start for w in a.ready(0, list(SENSORS), {})] == [4000]


def test_a_missing_departure_waits_a_second_past_the_grace_then_goes_without_it():
    a = assembler()
    for s in SENSORS[:3]:
        feed(a, s, 0, 0, 5500, departure=(4000, 4100))
    feed(a, "S4", 0, 0, 5500)
    # bound = first detection 4100 + grace 1000 = 5100; waiting until every sensor is at 6100
    assert a.ready(0, list(SENSORS), {}) == []
    for s in SENSORS:
        feed(a, s, 0, 5500, 700)
    (w,) = a.ready(0, list(SENSORS), {})
    assert w.start == 4000 and sorted(w.windows) == list(SENSORS)


def test_a_departure_detected_after_the_grace_does_not_move_the_window():
    a = assembler()
    for s in SENSORS[:3]:
        feed(a, s, 0, 0, 8000, departure=(4000, 4100))
    feed(a, "S4", 0, 0, 8000, departure=(4900, 5500))  # detected 1.4 s after the first: too late
    (w,) = a.ready(0, list(SENSORS), {})
    assert w.start == 4000


def test_an_older_pass_is_complete_as_it_stands_once_every_sensor_is_on_a_newer_one():
    a = assembler()
    for s in SENSORS[:3]:
        feed(a, s, 0, 0, 5500, departure=(3000, 3100))
    for s in SENSORS[:3]:
        feed(a, s, 1, 0, 100)
    online = ["S1", "S2", "S3"]
    windows = a.ready(1, online, {"S4": "offline"})
    assert [(w.pass_id, w.start) for w in windows] == [(0, 3000)]
    assert windows[0].problems == ["S4: offline"] and sorted(windows[0].windows) == online


def test_a_pass_without_any_departure_is_unusable_when_it_must_end():
    a = assembler()
    feed(a, "S1", 0, 0, 3000)
    st = a.passes[0]
    assert a.take(0, st, ["S1"], {}) is None
    w = a.take(0, st, ["S1"], {}, final=True)
    assert w is not None and w.unusable == "no departure detected by any sensor"
    axle = PassAssembler(SENSORS, 2.0, 1.0, 50, departure_source="axle")
    feed(axle, "S1", 0, 0, 3000)
    w = axle.take(0, axle.passes[0], ["S1"], {}, final=True)
    assert w is not None and w.unusable == "no departure detected by the axle detector"


def test_a_second_departure_is_noted_and_ignored_and_a_decided_pass_takes_nothing():
    a = assembler()
    feed(a, "S1", 0, 0, 1000, departure=(500, 600))
    notes = feed(a, "S1", 0, 1000, 1000, departure=(1500, 1600))
    assert notes == ["pass 0: S1: second departure at sample 1500 ignored (first at 500)"]
    assert a.passes[0].departures["S1"] == (500, 600)
    a.passes[0].done = True
    assert feed(a, "S1", 0, 2000, 1000) is None


def test_unusable_data_is_named_per_sensor_and_old_passes_are_forgotten():
    a = assembler()
    for s in SENSORS:
        for first in range(0, 7000, 1000):
            feed(a, s, 0, first, 1000, departure=(4000, 4100))
    a.passes[0].buffers["S2"].problems.append("clock jump of +0.500 s at sample 12000")
    del a.passes[0].buffers["S3"].blocks[5000]  # a gap inside the window
    (w,) = a.ready(0, list(SENSORS), {"S3": "offline"})
    assert w.problems[0] == "S2: clock jump of +0.500 s at sample 12000"
    assert w.problems[1].startswith("S3: gap: sample 5000 missing")
    assert sorted(w.windows) == ["S1", "S4"]
    for pid in (1, 2, 3):
        for s in SENSORS:
            feed(a, s, pid, 0, 7000, departure=(4000, 4100))
        a.ready(pid, list(SENSORS), {})
    assert sorted(a.passes) == [1, 2, 3]


def test_departure_reports_are_counted_per_sensor_and_pass():
    a = assembler()
    assert [a.count_departure_report("S1", 4) for _ in range(3)] == [1, 2, 3]
    assert (a.count_departure_report("S2", 4), a.count_departure_report("S1", 5)) == (1, 1)
