"""Truck (paper Table 2) and ISO 8608 road profile."""

import numpy as np
import pytest
import scipy.signal

from bridge_model.config import ConfigError
from scour_sim_node.config import RoadConfig, VehicleConfig
from scour_sim_node.road import generate_profile, iso8608_psd
from scour_sim_node.vehicle import G, Vehicle


def test_truck_eigenfrequencies_match_paper():
    f = Vehicle.from_config(VehicleConfig()).eigenfrequencies_hz()
    np.testing.assert_allclose(f, [1.43, 2.07, 8.86, 10.22], rtol=5e-3)


def test_static_axle_loads_carry_the_whole_truck():
    v = Vehicle.from_config(VehicleConfig())
    c = v.config
    total = c.body_mass_kg + c.front_axle_mass_kg + c.rear_axle_mass_kg
    assert v.static_axle_loads.sum() == pytest.approx(total * G)
    # Moment balance of the body about its centre of mass.
    body_front = v.static_axle_loads[0] - c.front_axle_mass_kg * G
    body_rear = v.static_axle_loads[1] - c.rear_axle_mass_kg * G
    assert body_front * c.front_to_cg_m == pytest.approx(body_rear * c.rear_to_cg_m)
    assert np.allclose(v.K, v.K.T) and np.allclose(v.C, v.C.T)


def test_mass_factor_scales_masses_only():
    heavy = Vehicle.from_config(VehicleConfig().scaled(1.2))
    base = Vehicle.from_config(VehicleConfig())
    assert heavy.static_axle_loads.sum() == pytest.approx(1.2 * base.static_axle_loads.sum())
    np.testing.assert_allclose(heavy.eigenfrequencies_hz(), base.eigenfrequencies_hz() / np.sqrt(1.2))
    with pytest.raises(ConfigError):
        VehicleConfig().scaled(-1.0)


def welch_mean(road_class: str, seeds: range) -> tuple[np.ndarray, np.ndarray]:
    psd = []
    for s in seeds:
        p = generate_profile(road_class, 0.0, 1000.0, np.random.default_rng(s))
        n, g = scipy.signal.welch(p.heights_m, fs=1.0 / p.spacing_m, nperseg=2048)
        psd.append(g)
    return n, np.mean(psd, axis=0)


def test_class_a_psd_within_20_percent_of_iso_line():
    n, g = welch_mean("A", range(12))
    band = (n >= 0.05) & (n <= 2.0)
    ratio = g[band] / iso8608_psd(n[band], 16e-6)
    assert ratio.min() > 0.8 and ratio.max() < 1.2, (ratio.min(), ratio.max())


def test_each_class_up_is_four_times_the_psd():
    rng = lambda: np.random.default_rng(7)  # noqa: E731
    heights = {c: generate_profile(c, -100.0, 60.0, rng()).heights_m for c in "ABCDE"}
    for lo, hi in zip("ABCD", "BCDE", strict=True):
        np.testing.assert_allclose(heights[hi], 2.0 * heights[lo], rtol=1e-12)  # amplitude ×2 = PSD ×4
    assert RoadConfig().gd_n0("C") == pytest.approx(16 * 16e-6)


def test_profile_is_seeded_and_covers_the_extent():
    a = generate_profile("B", -105.5, 60.0, np.random.default_rng(3))
    b = generate_profile("B", -105.5, 60.0, np.random.default_rng(3))
    c = generate_profile("B", -105.5, 60.0, np.random.default_rng(4))
    assert np.array_equal(a.heights_m, b.heights_m) and not np.array_equal(a.heights_m, c.heights_m)
    assert a.x[0] <= -105.5 and a.x[-1] >= 60.0
    assert np.all(generate_profile("smooth", 0, 10, np.random.default_rng(0)).heights_m == 0)
    with pytest.raises(ConfigError, match="road class"):
        generate_profile("F", 0, 10, np.random.default_rng(0))
