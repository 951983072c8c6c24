"""Local modes told by their shape over the sensors (one multi-channel pencil per window)."""

from __future__ import annotations

import math

import numpy as np

from locator_node.shaped import joint_fit, mac, shaped_mode

FS = 1000.0
SHAPES = {"west": {"S1": 1.0, "S2": 0.1, "S3": 0.05}, "east": {"S1": 0.05, "S2": 0.3, "S3": 1.0}}
"""Two close local modes, each strong at its own support's sensor (S1, S3), both seen at S2."""


def _decay(modes: dict[str, tuple[float, float]], seed: int, noise: float = 1e-4) -> dict[str, np.ndarray]:
    """Free decay at three sensors of the given modes (name → (Hz, ζ)), shaped as ``SHAPES``."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(3.0 * FS)) / FS
    out = {}
    for s in ("S1", "S2", "S3"):
        x = np.zeros_like(t)
        for name, (f, zeta) in modes.items():
            w = 2 * math.pi * f
            x += SHAPES[name][s] * np.exp(-zeta * w * t) * np.cos(w * math.sqrt(1 - zeta**2) * t + 0.3)
        out[s] = x + noise * rng.standard_normal(t.size)
    return out


def test_mac_is_one_for_parallel_and_zero_for_orthogonal_shapes():
    a = np.array([1.0, 2.0, 0.0])
    assert mac(a, 3 * a) == 1.0 and mac(a, np.array([0.0, 0.0, 1.0])) == 0.0 and mac(a, 0 * a) == 0.0


def test_each_of_two_close_modes_is_read_where_its_shape_is():
    """12.0 and 12.4 Hz at ζ 4 % overlap in every sensor's spectrum (half-power width ≈ 1 Hz):
    the shape, not the sensor's strongest pole, says which is which."""
    truth = {"west": (12.4, 0.04), "east": (12.0, 0.04)}
    fit = joint_fit(_decay(truth, 1), FS, 1.5, 250.0)
    assert fit is not None
    for mode, own in (("west", "S1"), ("east", "S3")):
        est = shaped_mode(mode, own, fit, SHAPES, (6.0, 13.0))
        assert est is not None and est.method == "pencil-joint"
        assert abs(est.frequency_hz / truth[mode][0] - 1.0) < 0.002
        assert 0 < est.sigma_hz < 0.05 and abs(est.damping_ratio - 0.04) < 0.005


def test_a_mode_absent_from_the_window_is_not_read_off_its_neighbour():
    """Only the east mode rings (the truck left far from the west support): the west band holds
    the east pole, strong at S1 too, but it is not shaped like the west mode."""
    fit = joint_fit(_decay({"east": (12.0, 0.04)}, 2), FS, 1.5, 250.0)
    assert fit is not None
    assert shaped_mode("west", "S1", fit, SHAPES, (6.0, 13.0)) is None
    east = shaped_mode("east", "S3", fit, SHAPES, (6.0, 13.0))
    assert east is not None and abs(east.frequency_hz - 12.0) < 0.02


def test_windows_that_cannot_be_fitted_give_none():
    good = _decay({"east": (12.0, 0.04)}, 3)
    assert joint_fit({"S1": good["S1"], "S2": np.full(3000, np.nan)}, FS, 1.5, 250.0) is None
    assert joint_fit({"S1": good["S1"][:40], "S2": good["S2"][:40]}, FS, 1.5, 250.0) is None
    fit = joint_fit({"S1": good["S1"], "S2": good["S2"]}, FS, 1.5, 250.0)
    assert fit is not None
    assert shaped_mode("east", "S3", fit, SHAPES, (6.0, 13.0)) is None  # its own sensor is missing
