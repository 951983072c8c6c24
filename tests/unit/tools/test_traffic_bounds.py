"""The traffic-bounds probe counts what test_traffic_graph bounds, from a run's alerts."""

from tools.traffic_bounds import figures


def _alert(stamp, supports, depth=None, candidates=()):
    return {"stamp": stamp, "supports": supports, "candidates": list(candidates),
            "depths_m": {} if depth is None else {supports[0]: depth}}  # fmt: skip


def test_figures_of_a_pier_stream():
    alerts = [
        _alert(1700, [], candidates=[["pier"]]),  # before the scour, undetermined
        _alert(1850, ["pier"], 0.8),
        _alert(1900, ["pier"], 1.05),
        _alert(1950, ["lhs"], 0.3),  # another support named
        _alert(2000, ["pier"], 1.6),
    ]
    got = figures(alerts, 1800.0, 1.0)
    assert got["alerts"] == 5 and got["naming"] == 4
    assert got["naming_another_support"] == 1 and got["before_the_scour"] == 1
    assert got["first_delay_s"] == 50 and round(got["first_depth_error_m"], 9) == -0.2
    assert round(got["median_depth_error_m"], 9) == 0.05  # depths 0.8, 1.05, 1.6 at the pier
    assert round(got["share_within_0_5_m"], 9) == round(2 / 3, 9)


def test_no_naming_alert_gives_counts_only():
    got = figures([_alert(1900, [], candidates=[["pier"], ["rhs"]])], 1800.0, 1.0)
    assert got == {"alerts": 1, "naming": 0, "naming_another_support": 0, "before_the_scour": 0}
