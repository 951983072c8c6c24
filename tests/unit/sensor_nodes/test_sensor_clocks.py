"""Issue 13, done-when 4: sensor clocks off by ±50 ppm — constant, or changed by 50 ppm between the
baseline and the test — raise no false alarm over 50 healthy passes; the bound, not an estimate.

A clock fast by ε reads every frequency (1 + ε)⁻¹ times the truth: 50 ppm moves M1 by 0.005 %,
against a baseline scatter of ≈ 0.01–0.02 % and a threshold of several σ, so the locator need not
estimate it. The same harness with a clock 100 × worse (5000 ppm, 0.5 %) alarms on ≥ 10 of 12 passes:
the test can fail, and the margin is measured.
"""

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from locator_node.locate import Locator, LocatorConfig
from scour_sim_node.config import PassSpec
from scour_sim_node.vbi import Pass
from scourwatch.studies.study import design_frequencies_hz
from sensor_nodes.offline import sensor_windows
from sensor_nodes.physics import SensorSpec

SENSORS = ["S1", "S2", "S3", "S4"]
BASELINE, HEALTHY = 10, 50
DENSITY_UG = 1.0  # a quiet sensor: the smallest scatter, so the clock's share of it is largest


@pytest.fixture(scope="module")
def passes():
    rng = np.random.default_rng(50)
    out = []
    for k in range(BASELINE + HEALTHY):
        spec = PassSpec(float(rng.uniform(30, 100)), str(rng.choice(list("ABC"))), 1000 + k,
                        mass_factor=float(rng.uniform(0.8, 1.2)))  # fmt: skip
        r = Pass(spec).run()
        out.append(r)
    return out


def alarms(passes, ppm_baseline: dict[str, float], ppm_test: dict[str, float]) -> tuple[int, int]:
    """(alarming healthy passes, passes decided) with each sensor's clock as given."""
    loc = Locator(design_frequencies_hz(), LocatorConfig(baseline_passes=BASELINE))
    n_alarm = n_decided = 0
    with threadpool_limits(1):  # small eigen-solves: threads only contend
        for k, r in enumerate(passes):
            ppm = ppm_baseline if k < BASELINE else ppm_test
            specs = {s: SensorSpec(DENSITY_UG, clock_ppm=ppm.get(s, 0.0)) for s in SENSORS}
            sensed = sensor_windows(r.accel, SENSORS, None, 7 + k, 1000.0, specs=specs)
            res = loc.process({s: w.window for s, w in sensed.items() if w.window is not None}, 1000.0)
            if k >= BASELINE:
                loc.reset_persistence()
                n_decided += not res.undecided
                n_alarm += bool(res.supports) or res.alarm
    return n_alarm, n_decided


@pytest.mark.parametrize(
    "baseline, test",
    [
        ({"S2": -50.0, "S4": 50.0}, {"S2": -50.0, "S4": 50.0}),  # constant, the sensors disagree
        ({"S2": 25.0, "S3": -50.0}, {"S1": 50.0, "S2": -25.0, "S3": 0.0, "S4": 50.0}),  # each moves 50 ppm
    ],
    ids=["constant", "changed-by-50ppm"],
)
def test_clock_errors_of_50_ppm_raise_no_false_alarm(passes, baseline, test):
    n_alarm, n_decided = alarms(passes, baseline, test)
    assert n_decided >= HEALTHY - 2  # the passes were decided, not skipped
    assert n_alarm == 0


def test_a_clock_100_times_worse_does_alarm(passes):
    """The margin: 5000 ppm between baseline and test (0.5 % on every mode) is seen (on 12 passes:
    each alarm runs the inversion, seconds apiece)."""
    n_alarm, _ = alarms(passes[: BASELINE + 12], {}, {s: 5000.0 for s in SENSORS})
    assert n_alarm >= 10
