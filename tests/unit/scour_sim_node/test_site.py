"""The seasons' world (issue 14): a seeded site, Stefan's frost, frozen springs, closed-form decay."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bridge_model.config import BridgeConfig, ConfigError, FrozenGround, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import labelled_frequencies
from scour_sim_node.config import PassSpec, SimulationConfig
from scour_sim_node.modal import free_decay, modal_basis
from scour_sim_node.site import FrostConfig, SiteConfig, frost_layers, simulate_weather, stefan_depth_m
from scour_sim_node.vbi import Pass, bridge_dynamics, free_vibration
from tests.support.paths import ROOT

SITES = ("sites/mild.yaml", "sites/continental.yaml")


def test_stefan_frost_and_thaw_by_hand() -> None:
    # 9 days at −10 °C: FDD 90, h = 0.04·√90 = 0.3795 m; then +5 °C days thaw from the top at
    # h_t = 0.06·√(5n): the layer is [h_t, h] until h_t ≥ h, i.e. 5n ≥ (0.3795/0.06)² = 40, n = 8.
    frost = FrostConfig(stefan_beta_m=0.04, thaw_beta_m=0.06)
    daily = np.array([-10.0] * 9 + [5.0] * 10)
    top, bottom = frost_layers(daily, frost)
    assert bottom[8] == pytest.approx(0.04 * math.sqrt(90.0), rel=1e-12)
    assert top[8] == 0.0
    assert top[11] == pytest.approx(0.06 * math.sqrt(15.0), rel=1e-12)
    assert bottom[11] == pytest.approx(0.04 * math.sqrt(90.0), rel=1e-12)
    assert bottom[15] > top[15] > 0  # 7 thaw days: 0.06·√35 = 0.355 < 0.3795
    assert bottom[16] == top[16] == 0.0  # 8 days: 0.06·√40 = 0.3795 — thawed through
    # a cold day during the thaw refreezes the top first (TDD paid back)
    top2, bottom2 = frost_layers(np.array([-10.0] * 9 + [5.0, 5.0, -10.0]), frost)
    assert top2[-1] == 0.0 and bottom2[-1] == pytest.approx(bottom[8])
    assert stefan_depth_m(400.0, 0.05) == pytest.approx(1.0)


@pytest.mark.parametrize("path", SITES)
def test_site_weather_is_seeded_and_its_parts_add_up(path: str) -> None:
    site = SiteConfig.from_yaml(path)
    a, b = simulate_weather(site, 30, seed=4), simulate_weather(site, 30, seed=4)
    assert np.array_equal(a.air_c, b.air_c) and np.array_equal(a.frost_bottom_m, b.frost_bottom_m)
    assert not np.array_equal(a.air_c, simulate_weather(site, 30, seed=5).air_c)
    np.testing.assert_allclose(a.air_c, a.annual_c + a.anomaly_c + a.daily_c, atol=1e-12)


def test_weather_statistics_match_the_site_parameters() -> None:
    site = SiteConfig.from_yaml("sites/continental.yaml")
    w = simulate_weather(site, 365 * 20, seed=11)
    day_anomaly = w.anomaly_c[:-1][12::24]  # at noon: the day's own AR(1) value
    assert np.std(day_anomaly) == pytest.approx(site.weather_sigma_c, rel=0.1)
    r1 = np.corrcoef(day_anomaly[:-1], day_anomaly[1:])[0, 1]
    assert r1 == pytest.approx(math.exp(-1.0 / site.weather_correlation_days), abs=0.03)
    assert np.mean(w.annual_c) == pytest.approx(site.mean_c, abs=0.05)
    assert np.ptp(w.daily_c) == pytest.approx(2 * site.daily_amplitude_c, rel=1e-3)
    first_year = (w.hours >= 0) & (w.hours < 365 * 24)
    coldest = w.hours[first_year][np.argmin(w.annual_c[first_year])] / 24 + w.start_day
    assert coldest == pytest.approx(site.coldest_day_of_year, abs=0.1)
    # a continental winter freezes the abutments' ground, a mild one does not
    assert w.frost_bottom_m.max() > 0.4
    mild = simulate_weather(SiteConfig.from_yaml("sites/mild.yaml"), 365 * 5, seed=11)
    assert mild.frost_bottom_m.max() == 0.0


def test_site_file_errors_name_the_key() -> None:
    with pytest.raises(ConfigError, match="missing weather_sigma_c"):
        SiteConfig.from_dict(
            {
                k: 1.0
                for k in (
                    "mean_c",
                    "annual_amplitude_c",
                    "coldest_day_of_year",
                    "daily_amplitude_c",
                    "weather_correlation_days",
                )
            }
        )
    good = dict(mean_c=5.0, annual_amplitude_c=10.0, coldest_day_of_year=20, daily_amplitude_c=4.0,
                weather_sigma_c=3.0, weather_correlation_days=3.0)  # fmt: skip
    assert SiteConfig.from_dict(good).frost.frozen_factor == 10.0
    with pytest.raises(ConfigError, match="weather_correlation_days"):
        SiteConfig.from_dict({**good, "weather_correlation_days": 0})
    with pytest.raises(ConfigError, match=r"frost\.stefan_beta_m"):
        SiteConfig.from_dict({**good, "frost": {"stefan_beta_m": -1}})
    with pytest.raises(ConfigError, match="unknown key"):
        SiteConfig.from_dict({**good, "humidity": 3})


def test_frozen_layer_stiffens_its_springs_share_by_hand() -> None:
    fz = FrozenGround(0.2, 1.1, 10.0)
    # tributaries (z − 0.5, z]: (0, 0.5] has 0.3 m frozen, (0.5, 1.0] all, (1.0, 1.5] 0.1 m, (1.5, 2] none
    np.testing.assert_allclose(
        fz.stiffening("lhs", [0.5, 1.0, 1.5, 2.0], 0.5), [1 + 9 * 0.6, 10, 1 + 9 * 0.2, 1]
    )
    np.testing.assert_allclose(fz.stiffening("pier", [0.5, 1.0], 0.5), [1, 1])
    with pytest.raises(ConfigError):
        FrozenGround(1.0, 0.5, 10.0)


def test_frozen_abutments_raise_their_modes_not_the_piers() -> None:
    base = labelled_frequencies(assemble(BridgeConfig()))
    frozen = labelled_frequencies(
        assemble(dataclasses.replace(BridgeConfig(), frozen=FrozenGround(0.0, 0.6, 10.0)))
    )
    shift = {m: 100 * (frozen[m] / base[m] - 1) for m in base}
    assert shift["M4"] > 5 and shift["M5"] > 5 and shift["M1"] > 1
    assert abs(shift["M6"]) < 0.2  # the pier's bed does not freeze
    # and a frozen layer changes nothing where scour took the springs
    scoured = ScourState(lhs=1.0, rhs=1.0)
    a = labelled_frequencies(assemble(BridgeConfig(), scoured))
    b = labelled_frequencies(
        assemble(dataclasses.replace(BridgeConfig(), frozen=FrozenGround(0.0, 0.9, 10.0)), scoured)
    )
    assert b["M4"] == pytest.approx(a["M4"], rel=1e-12)


@pytest.mark.parametrize("k", [0, 5])
def test_closed_form_decay_is_the_limit_of_wilson_theta(k: int) -> None:
    """One mode released from rest: the closed form against the graph's Wilson-θ kernel at
    1 ms and at 0.25 ms — the kernel's error falls 16× (second order) onto the closed form.
    (Not down to 0.1 ms: there M1's error, 2.7e-6, meets a floor of ≈ 1e-6 — the two eigen-solves'
    M1 differ by ~1e-7 on some BLAS builds, a phase drift over 4 s — and fell only 90×, not 100×.)"""
    bridge = BridgeConfig()
    basis = modal_basis(bridge)
    errors = []
    for dt in (1e-3, 2.5e-4):
        dyn = bridge_dynamics(bridge, ScourState(), SimulationConfig(dt=dt))
        q0 = np.zeros(dyn.omega.size)
        q0[k] = 1e-3
        n = round(4.0 / dt)
        wilson, _ = free_vibration(dyn, q0, n, dt)
        exact = free_decay(basis, dyn.phi[:, k] * 1e-3, np.zeros(dyn.phi.shape[0]), n + 1, 1.0 / dt)
        errors.append(float(np.sqrt(np.mean((exact - wilson) ** 2) / np.mean(wilson**2))))
    assert errors[1] < 2e-3
    assert errors[0] / errors[1] == pytest.approx(16.0, rel=0.05)


def test_departure_state_continues_the_pass() -> None:
    p = Pass(PassSpec(70.0, "A", 3, ScourState()))
    u0, v0, i0 = p.departure_state()
    assert i0 * p.sim.dt > p.departure_time
    r = p.run()
    dyn = p.dyn
    q0 = dyn.phi.T @ (dyn.model.M @ u0)
    qd0 = dyn.phi.T @ (dyn.model.M @ v0)
    acc, _ = free_vibration(dyn, q0, 4000, p.sim.dt, qd0)
    ref = r.accel[i0 : i0 + 4001]
    assert np.sqrt(np.mean((acc - ref) ** 2) / np.mean(ref**2)) < 0.02


def test_thermometer_readings_carry_their_noise_and_resolution() -> None:
    from scour_sim_node.thermometer import ThermometerSpec, read

    spec = ThermometerSpec(sigma_c=0.2, resolution_c=0.0625)
    true = np.full(200_000, 7.3)
    y = read(spec, true, np.random.default_rng(1))
    assert np.allclose(y / 0.0625, np.round(y / 0.0625), atol=1e-9)  # every reading on a step
    assert float(np.mean(y)) == pytest.approx(7.3, abs=0.002)
    # rounding adds step²/12 to the noise's variance (the step is a third of σ: the rule holds)
    assert float(np.var(y)) == pytest.approx(spec.variance_c2, rel=0.02)
    assert spec.variance_c2 == pytest.approx(0.04 + 0.0625**2 / 12)
    with pytest.raises(ConfigError, match=r"thermometers.sigma_c = -1: must be in"):
        ThermometerSpec(sigma_c=-1)


def test_a_site_scenario_places_passes_on_days_and_names_bad_fields(tmp_path) -> None:
    from scour_sim_node.site import site_readings
    from scour_sim_node.world import World

    (tmp_path / "sites").mkdir()
    mild = (ROOT / "sites" / "mild.yaml").read_text()
    (tmp_path / "sites" / "here.yaml").write_text(mild.replace("name: mild", "name: here"))
    doc = {
        "site": {
            "file": "sites/here.yaml",
            "days": 3,
            "start_day_of_year": 150,
            "thermometers": {"interval_s": 900},
        },
        "passes": [{"day": 0.5}, {"day": 1.25, "scour": {"pier": 0.3}}],
    }
    import yaml

    (tmp_path / "s.yaml").write_text(yaml.safe_dump(doc))
    w = World.from_yaml(tmp_path / "s.yaml")  # the site file found next to the scenario
    assert w.site is not None and w.site.site.name == "here" and w.site.seed == w.seed
    assert [p.day for p in w.passes] == [0.5, 1.25]
    t, values = site_readings(w.site)
    assert t[1] - t[0] == 900 and t[-1] < 3 * 86_400 and set(values) == {"air", "deck"}
    weather = w.site.weather()
    err = values["deck"] - weather.at(t / 86_400, "deck_c")
    assert float(np.max(np.abs(err))) < 6 * 0.1 + 0.0625  # the true deck, within its noise
    _, v2 = site_readings(w.site)
    assert np.array_equal(v2["air"], values["air"])  # seeded
    inline = {**doc, "site": {**SiteConfig.from_yaml(ROOT / "sites" / "mild.yaml").__dict__, "days": 3}}
    inline["site"].pop("frost"), inline["site"].pop("material")
    assert World.from_scenario(inline).site.site.mean_c == w.site.site.mean_c  # type: ignore[union-attr]
    for patch, needle in (
        ({"passes": [{"day": 0.5}, {}]}, r"passes\[1\].day: missing"),
        ({"passes": [{"day": 2.0}, {"day": 1.0}]}, r"passes\[1\].day = 1: before passes\[0\]"),
        ({"passes": [{"day": 3.5}]}, r"passes\[0\].day = 3.5: the site runs 3 days"),
        ({"site": {**doc["site"], "days": 0}}, r"site.days = 0: must be a whole number"),
        ({"site": {**doc["site"], "mean_c": 3}}, r"site.mean_c: give the site's keys in its file or inline"),
        ({"site": {**doc["site"], "thermometers": {"noise": 1}}}, r"site.thermometers.noise: unknown key"),
    ):
        with pytest.raises(ConfigError, match=needle):
            World.from_scenario({**doc, **patch}, tmp_path)
    with pytest.raises(ConfigError, match=r"passes\[0\].day: a pass's day needs a site"):
        World.from_scenario({"passes": [{"day": 1.0}]})
