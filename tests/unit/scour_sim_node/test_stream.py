"""The fleet and the many-vehicle stream kernel (issue 15, done-when 1)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from scour_sim_node.config import ConfigError, PassSpec, SimulationConfig, VehicleConfig
from scour_sim_node.fleet import FLEET, G, car, truck2, truck5, vehicle
from scour_sim_node.road import generate_profile
from scour_sim_node.stream import Stream, StreamVehicle
from scour_sim_node.vbi import Pass
from scour_sim_node.vehicle import Vehicle
from tests.support.paths import ROOT

SIM = SimulationConfig(approach_m=20.0, free_vibration_s=2.0)


def test_fleet_models_against_hand_statics_and_published_ride_frequencies() -> None:
    # truck2 is the paper's truck: the same matrices and static loads as the pass's own model.
    paper = Vehicle.from_config(VehicleConfig().scaled(1.3))
    t2 = truck2(1.3)
    for a, b in ((t2.M, paper.M), (t2.C, paper.C), (t2.K, paper.K)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(t2.static_axle_loads, paper.static_axle_loads, rtol=1e-12)
    # The README's table: gross masses and lengths.
    assert [(vehicle(k).gross_mass_kg, round(vehicle(k).length_m, 2)) for k in FLEET] == [
        (1_350.0, 2.6),
        (15_100.0, 5.5),
        (40_000.0, 12.11),
    ]
    # Every model carries its own weight (statics, to round-off).
    for kind in FLEET:
        v = vehicle(kind)
        assert v.static_axle_loads.sum() == pytest.approx(v.gross_mass_kg * G, rel=1e-9)
        assert np.all(v.static_axle_loads > 0)
    # truck5 at 40 t: within 2 % of the hand statics with the tridem's load at its centre
    # (5.95 / 10.26 / 23.79 t; the springs let the trailer's pitch lean it forward), inside the EU's
    # axle limits (drive 11.5 t, tridem 24 t: Directive 96/53/EC).
    t5 = truck5()
    assert t5.gross_mass_kg == pytest.approx(40_000.0)
    tonnes = t5.static_axle_loads / G / 1000.0
    hand = (5.95, 10.26, 23.79)
    for got, want in zip((tonnes[0], tonnes[1], tonnes[2:].sum()), hand, strict=True):
        assert got == pytest.approx(want, rel=0.02)
    assert tonnes[1] <= 11.5 and tonnes[2:].sum() <= 24.0
    assert t5.axle_offsets_m[2] - t5.axle_offsets_m[3] == pytest.approx(1.31)
    # Ride: a car's body 1–1.5 Hz, wheel hop 10–15 Hz (Gillespie 1992); heavy vehicles' axle hop
    # 8–15 Hz (Cebon 1999).
    f = car().eigenfrequencies_hz()
    assert 1.0 <= f[0] <= f[1] <= 1.5 and 10.0 <= f[2] <= f[3] <= 15.0
    f5 = truck5().eigenfrequencies_hz()
    assert np.all((f5[-5:] >= 8.0) & (f5[-5:] <= 15.0))
    # An empty trailer (0.15 of the loaded one's sprung mass) unloads the tridem most.
    empty = truck5(0.15).static_axle_loads / G / 1000.0
    assert empty.sum() == pytest.approx((40_000.0 - 0.85 * 30_150.0) / 1000.0, rel=1e-9)
    assert empty[2:].sum() < 0.4 * tonnes[2:].sum() and empty[0] < tonnes[0]


def test_fleet_refuses_bad_input() -> None:
    with pytest.raises(ConfigError, match="unknown, choose one of car, truck2, truck5"):
        vehicle("bus")
    with pytest.raises(ConfigError, match="mass_factor"):
        truck5(-1.0)
    with pytest.raises(ConfigError, match="enters_s"):
        StreamVehicle(car(), 20.0, -1.0)


def test_one_truck_in_a_stream_is_the_pass() -> None:
    spec = PassSpec(speed_kmh=60.0, road_class="B", seed=3)
    p = Pass(spec, sim=SIM)
    want = p.run()
    v = spec.speed_m_per_s
    got = Stream([StreamVehicle(truck2(), v, SIM.approach_m / v)], p.duration_s, p.road, sim=SIM).run()
    assert got.accel.shape == want.accel.shape
    scale = np.abs(want.accel).max()
    assert np.abs(got.accel - want.accel).max() <= 1e-9 * scale
    np.testing.assert_array_equal(got.vbi_iterations, want.vbi_iterations)


ROAD = generate_profile("B", -60.0, 100.0, np.random.default_rng(4))
TRAFFIC = [
    StreamVehicle(truck5(0.8), 22.0, 0.9),
    StreamVehicle(car(1.1), 30.0, 1.4),
    StreamVehicle(truck2(), 16.0, 0.2),
]


def _run(vehicles: list[StreamVehicle], coupled: bool, tol: float = 0.01) -> Stream:
    sim = dataclasses.replace(SIM, vbi_tolerance=tol, vbi_max_iterations=200)
    return Stream(vehicles, 6.0, ROAD, sim=sim, coupled=coupled)


def test_moving_forces_superpose_and_the_coupled_stream_converges() -> None:
    stream = _run(TRAFFIC, False)
    truth = stream.truth()
    deck_m = stream.dyn.deck_length_m
    # The truck5 (front axle to last: 12.11 m) leaves when its last axle is off the deck.
    assert truth[1]["vehicle"] == "truck5"
    assert truth[1]["leaves_s"] == pytest.approx(0.9 + (deck_m + 12.11) / 22.0)
    assert truth[0]["leaves_s"] > truth[2]["enters_s"]  # overlapping on the deck
    together = stream.run()
    assert together.axles_on_deck.max() >= 9  # all three at once (5 + 2 + 2 axles)
    alone = [_run([v], False).run() for v in TRAFFIC]
    for key in ("accel", "disp"):
        total = sum(getattr(r, key) for r in alone)
        err = np.abs(getattr(together, key) - total).max() / np.abs(total).max()
        assert err <= 1e-9, key
    # Coupled: the result converges as the tolerance tightens (error against 1e-9).
    ref = _run(TRAFFIC, True, 1e-9).run()
    scale = np.abs(ref.accel).max()
    errs = [
        np.abs(_run(TRAFFIC, True, tol).run().accel - ref.accel).max() / scale for tol in (1e-2, 1e-4, 1e-6)
    ]
    assert errs[0] >= errs[1] >= errs[2] and errs[2] <= 0.05 * errs[0] and errs[0] <= 1e-4
    # … and the coupling matters here (the moving forces differ by percents).
    assert np.abs(ref.accel - together.accel).max() / scale >= 0.01


def test_a_scour_change_waits_for_an_empty_deck_and_the_bridge_rings_at_its_new_frequency() -> None:
    from bridge_model.config import BridgeConfig, ScourState
    from scour_sim_node.stream import ScourChange
    from scour_sim_node.vbi import bridge_dynamics

    truck = [StreamVehicle(truck5(), 20.0, 0.5)]
    base = Stream(truck, 30.0, ROAD, sim=SIM).run()
    # Asked for at 2 s while the truck is on the deck: taken in once its last axle has left.
    noop = Stream(truck, 30.0, ROAD, sim=SIM, scour_schedule=(ScourChange(2.0, ScourState()),))
    (when,) = noop.scour_truth()
    leaves = truck[0].leaves_s(noop.dyn.deck_length_m)
    assert leaves < when["effective_s"] <= leaves + 2 * SIM.dt
    # Carrying the state into the same modes changes nothing (φᵀMφ = I, to round-off) …
    got = noop.run()
    assert np.abs(got.accel - base.accel).max() <= 1e-9 * np.abs(base.accel).max()
    # … and into a scoured bridge's modes, the free vibration rings at the scoured M1.
    scoured = ScourState(pier=2.0)
    run = Stream(truck, 60.0, ROAD, sim=SIM, scour_schedule=(ScourChange(2.0, scoured),)).run()
    f1_new = bridge_dynamics(BridgeConfig(), scoured, SIM).omega[0] / (2 * np.pi)
    f1_old = bridge_dynamics(BridgeConfig(), ScourState(), SIM).omega[0] / (2 * np.pi)
    x = run.disp[int(10 / SIM.dt) :, 1]
    spectrum = np.abs(np.fft.rfft(x * np.hanning(x.size), 1 << 20))
    f = np.fft.rfftfreq(1 << 20, SIM.dt)
    band = (f > 0.5) & (f < 3.0)
    peak = f[band][np.argmax(spectrum[band])]
    assert abs(peak - f1_new) <= 0.002 * f1_new < abs(f1_old - f1_new)


def test_traffic_draws_its_rate_mix_and_headways_seeded() -> None:
    from scour_sim_node.traffic import TrafficConfig, arrivals, vehicles

    cfg = TrafficConfig.from_dict(
        {
            "duration_s": 36_000,
            "vehicles_per_hour": 300,
            "mix": {"car": 0.7, "truck2": 0.2, "truck5": 0.1},
            "speed_kmh": [50, 80],
            "min_headway_s": 2.0,
            "seed": 9,
        }
    )
    vs = vehicles(cfg)
    n = len(vs)
    # Gaps are 2 s + Exp(mean 10 s): the count over 10 h is 3000 ± √3000·(10/12) (renewal CLT).
    assert abs(n - 3000) <= 4 * np.sqrt(3000) * 10 / 12
    gaps = np.diff([v.enters_s for v in vs])
    assert gaps.min() >= 2.0 and np.mean(gaps) == pytest.approx(12.0, rel=0.05)
    for kind, share in (("car", 0.7), ("truck2", 0.2), ("truck5", 0.1)):
        k = sum(v.model.name == kind for v in vs)
        assert abs(k - share * n) <= 4 * np.sqrt(n * share * (1 - share)), kind
    speeds = np.array([v.speed_m_per_s * 3.6 for v in vs])
    assert speeds.min() >= 50 and speeds.max() <= 80
    assert [v.enters_s for v in vehicles(cfg)] == [v.enters_s for v in vs]  # seeded
    # A day's profile: no vehicle in an hour whose rate is 0.
    day = TrafficConfig(duration_s=86_400, vehicles_per_hour=tuple([0.0] * 6 + [200.0] * 18), seed=1)
    t = np.array(arrivals(day, np.random.default_rng(1)))
    assert t.min() >= 6 * 3600 and abs(t.size - 18 * 200) <= 4 * np.sqrt(18 * 200)


def test_traffic_refuses_bad_input() -> None:
    from scour_sim_node.traffic import TrafficConfig

    bad = [
        ({"mix": {"car": 0.5}}, "add up to 0.5"),
        ({"mix": {"bus": 1.0}}, "traffic.mix.bus: unknown vehicle"),
        ({"vehicles_per_hour": 4000, "min_headway_s": 1.0}, "more than one vehicle per"),
        ({"vehicles_per_hour": [1, 2]}, "expected 1 or 24"),
        ({"speed_kmh": [90, 40]}, "need 5 ≤ lo ≤ hi"),
        ({"duration": 10}, "traffic.duration: unknown key"),
        ({"road_class": "Z"}, "road_class = 'Z'"),
    ]
    for raw, message in bad:
        with pytest.raises(ConfigError, match=message):
            TrafficConfig.from_dict(raw)
    with pytest.raises(ConfigError, match=r"scour_schedule\[0\]: scour pier = 15"):
        TrafficConfig.from_dict({}, [{"at_s": 10, "scour": {"pier": 15.0}}])
    with pytest.raises(
        ConfigError, match=r"scour_schedule\[1\].at_s = 5: must be in \[0, duration_s\] and in order"
    ):
        TrafficConfig.from_dict({}, [{"at_s": 10, "scour": {"pier": 1.0}}, {"at_s": 5, "scour": {}}])


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ({"traffic": {"duration_s": 60}, "passes": [{"speed_kmh": 30}]}, "either passes or traffic"),
        ({"passes": [{"speed_kmh": 30}], "scour_schedule": []}, "only a traffic scenario"),
        ({"traffic": {"duration_s": 60}, "baseline_passes": 3}, "counts baseline_windows"),
        ({"passes": [{"speed_kmh": 30}], "baseline_windows": 5}, "only a traffic scenario has windows"),
        ({"traffic": {"duration_s": 60}, "faults": [{"sensor": "S1", "kind": "gap"}]}, "has none"),
        ({"traffic": {"duration_s": 60, "lanes": 2}}, "traffic.lanes: unknown key"),
        ({"traffic": {"duration_s": 60}, "scour_schedule": [{"at_s": 90, "scour": {"pier": 1}}]},
         "scour_schedule[0].at_s = 90"),
        ({"traffic": {"duration_s": 60}, "scour_schedule": [{"at_s": 9, "scour": {"deck": 1}}]},
         "scour_schedule[0].scour.deck: unknown support"),
        ({"traffic": {"duration_s": 60}, "baseline_windows": 1}, "baseline_windows"),
    ],
)  # fmt: skip
def test_a_traffic_scenario_says_what_is_wrong(tmp_path, doc, needle) -> None:
    import yaml

    from scourwatch.graph.scenario import Scenario

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as err:
        Scenario.from_yaml(path)
    assert needle in str(err.value)


def test_the_shipped_traffic_scenarios_read_and_round_trip(tmp_path) -> None:
    """scenarios/traffic*.yaml: two hours at 120 vehicles/h, the pier one scoured to 1 m at 30 min;
    ``to_dict`` writes a file that reads back to the same scenario."""
    import yaml

    from scourwatch.graph.scenario import Scenario

    root = ROOT / "scenarios"
    healthy, pier = (Scenario.from_yaml(root / f"{n}.yaml") for n in ("traffic", "traffic_pier"))
    for s in (healthy, pier):
        assert s.stream and s.passes == () and s.baseline_passes == 20
        assert s.world.traffic.duration_s == 7200 and s.world.traffic.vehicles_per_hour == (120.0,)
        back = tmp_path / "back.yaml"
        back.write_text(yaml.safe_dump(s.to_dict()))
        assert Scenario.from_yaml(back) == s
    assert healthy.world.traffic.scour_schedule == ()
    (change,) = pier.world.traffic.scour_schedule
    assert change.at_s == 1800 and change.scour.pier == 1.0


def test_a_stream_s_locator_gets_the_stream_alarm_unless_the_params_file_says_otherwise(tmp_path) -> None:
    """Thousands of windows a day: a traffic scenario's locator is started at 1e-6 per window and
    2 windows in a row (locator_node.stream), a pass scenario's keeps the node defaults, and a
    params file's own values win."""
    from locator_node.stream import STREAM_FALSE_ALARM_RATE, STREAM_PERSIST
    from scourwatch.graph.nodes import node_commands
    from scourwatch.graph.scenario import Scenario

    root = ROOT / "scenarios"
    stream = Scenario.from_yaml(root / "traffic.yaml")
    cmds = dict(node_commands(root / "traffic.yaml", stream, None, None, {}))
    assert (STREAM_FALSE_ALARM_RATE, STREAM_PERSIST) == (1e-6, 2)
    assert "false_alarm_rate:=1.0e-06" in cmds["scour_locator"] and "persist:=2" in cmds["scour_locator"]
    passes = Scenario.from_yaml(root / "default.yaml")
    plain = dict(node_commands(root / "default.yaml", passes, None, None, {}))["scour_locator"]
    assert not any(a.startswith(("false_alarm_rate:=", "persist:=")) for a in plain)
    params = tmp_path / "params.yaml"
    params.write_text("scour_locator:\n  ros__parameters:\n    persist: 3\n")
    mine = dict(node_commands(root / "traffic.yaml", stream, params, None, {}))["scour_locator"]
    assert "persist:=2" not in mine and "false_alarm_rate:=1.0e-06" in mine
