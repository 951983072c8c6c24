"""The locator's compensation (issue 14): thermometers, the two models, calibrated residual scores,
and frost suspension — against hand calculations and synthetic laws with known answers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.stats

from locator_node.baseline import threshold
from locator_node.compensate import (
    LAGS_H,
    Compensation,
    Conditions,
    Thermometers,
    fit_hinge_lag,
)
from locator_node.identify import ModalEstimate
from locator_node.locate import PLAN, Locator, LocatorConfig
from scourwatch.studies.study import design_frequencies_hz


def test_thermometer_lag_and_frost_index_by_hand() -> None:
    th = Thermometers()
    th.add(0.0, 5.0, 0.0)
    th.add(1.0 / 24, 5.0, 10.0)  # one hour later the deck reads 10 °C
    c = th.conditions(1.0 / 24)
    assert c is not None
    i8 = LAGS_H.index(8.0)
    assert c.deck_lagged_c[0] == 10.0
    assert c.deck_lagged_c[i8] == pytest.approx(10.0 * (1 - math.exp(-1 / 8)), rel=1e-12)
    # daily means of the air: 3 days at −5 °C → 15 °C·day; then +4 °C days pay it back, 2 × 4 a day
    th = Thermometers()
    for day in range(3):
        for h in range(24):
            th.add(day + h / 24, -5.0, -5.0)
    th.add(3.0, 4.0, 4.0)  # closes day 2
    assert th.frost_index_cday == pytest.approx(15.0)
    for day in range(3, 4):
        for h in range(1, 24):
            th.add(day + h / 24, 4.0, 4.0)
        th.add(day + 1.0, 4.0, 4.0)
    assert th.frost_index_cday == pytest.approx(7.0)  # 15 − 2·4
    for day in range(4, 5):
        for h in range(1, 24):
            th.add(day + h / 24, 4.0, 4.0)
        th.add(day + 1.0, 4.0, 4.0)
    assert th.frost_index_cday == 0.0  # 7 − 8 < 0 → 0 after the 2nd warm day
    c = th.conditions(5.0)
    assert c is not None and c.days_since_frost == pytest.approx(1.0)  # the last frost day ended at 4
    assert c.frost_possible  # within the 2-day thaw margin
    assert not Conditions(7.0, c.deck_lagged_c, 4.0, 0.0, 3.0).frost_possible
    # a cold day during the thaw refreezes the thawed top first: it pays the thawing index back
    # day for day instead of adding to the freezing one (the ground thaws when TDD ≥ ½·FDD)
    th = Thermometers()
    means = [-5.0, -5.0, -5.0, 4.0, -2.0, 3.0, 3.0]
    expected = [5.0, 10.0, 15.0, 15.0 - 4 / 0.5, 15.0 - 2 / 0.5, 15.0 - 5 / 0.5, 0.0]
    for day in range(len(means) + 1):
        mean = means[day] if day < len(means) else 0.0
        th.add(float(day), mean, mean)  # a day's first reading closes the day before
        if day:
            assert th.frost_index_cday == pytest.approx(expected[day - 1]), (day, th)
        if day < len(means):
            for h in range(1, 24):
                th.add(day + h / 24, mean, mean)
    assert (th.freezing_index_cday, th.thawing_index_cday) == (0.0, 0.0)  # TDD 8 ≥ ½·15: thawed, both reset


def _series(n: int, seed: int) -> tuple[list[Conditions], np.ndarray]:
    """Windows every 3 h with a deck temperature that has daily and weekly swings."""
    th = Thermometers()
    rng = np.random.default_rng(seed)
    t_read = np.arange(0, n / 8 + 1, 1 / 144)
    deck = (
        10
        + 6 * np.sin(2 * np.pi * t_read)
        + 5 * np.sin(2 * np.pi * t_read / 9)
        + rng.normal(0, 0.1, t_read.size)
    )
    conds = []
    k = 0
    for t in np.arange(n) / 8 + 0.5:
        while k < t_read.size and t_read[k] <= t:
            th.add(float(t_read[k]), 10.0, float(deck[k]))
            k += 1
        c = th.conditions(float(t))
        assert c is not None
        conds.append(c)
    return conds, deck


def test_hinge_lag_recovers_a_lagged_linear_law() -> None:
    conds, _ = _series(400, 1)
    i8 = LAGS_H.index(8.0)
    rng = np.random.default_rng(2)
    f = 1.43 - 0.0009 * np.array([c.deck_lagged_c[i8] for c in conds]) + rng.normal(0, 2e-4, len(conds))
    fit = fit_hinge_lag(conds, f)
    assert 8.0 in fit.lags_h and not fit.hinge  # no cold in the training: no freezing hinge
    assert fit.scale_hz == pytest.approx(2e-4, rel=0.1)
    # it predicts the law, also 10 °C beyond what it was trained on (within half its scatter)
    hot = Conditions(0.0, tuple(t + 10.0 for t in conds[0].deck_lagged_c), 20.0, 0.0, math.inf)
    law = 1.43 - 0.0009 * hot.deck_lagged_c[i8]
    assert abs(fit.predict(hot)[0] - law) < 1e-4


def test_compensated_scores_hold_their_false_alarm_rate() -> None:
    """Student-t scores: on fresh healthy windows the share beyond the 1 % threshold is 1 %
    (binomial 99.9 % interval), and a 0.25 % drop is far beyond it."""
    conds, _ = _series(3000, 3)
    i8 = LAGS_H.index(8.0)
    rng = np.random.default_rng(4)
    law = np.array([1.43 - 0.0009 * c.deck_lagged_c[i8] for c in conds])
    f = law + rng.normal(0, 2e-4, law.size)
    comp = Compensation("hinge-lag")
    for c, fi in zip(conds[:300], f[:300], strict=True):
        assert comp.add(c, {"S2/M1": (float(fi), math.nan)})
    comp.fit(("S2/M1",))
    z = np.array(
        [
            comp.scores(c, {"S2/M1": (float(fi), math.nan)})["S2/M1"].z
            for c, fi in zip(conds[300:], f[300:], strict=True)
        ]
    )
    dof = comp.hinge["S2/M1"].dof
    zstar = threshold(0.01, 1, dof)
    k = int(np.sum(z < -zstar))
    lo, hi = scipy.stats.binom.ppf([0.0005, 0.9995], z.size, 0.01)
    assert lo <= k <= hi
    dropped = comp.scores(conds[500], {"S2/M1": (float(law[500] * 0.9975), math.nan)})["S2/M1"]
    assert dropped.z < -5 * zstar and dropped.shift_percent == pytest.approx(-0.25, abs=0.05)


def test_pca_projects_out_the_common_driver() -> None:
    rng = np.random.default_rng(5)
    temp = rng.uniform(-5, 30, 400)
    modes = ["S2/M1", "S1/M4", "S3/M5", "S4/M6"]
    base = np.array([1.43, 12.1, 12.6, 16.0])
    slope = np.array([-0.001, -0.0005, -0.0006, -0.0009])
    F = base + np.outer(temp, slope * base) + rng.normal(0, 1e-4, (400, 4)) * base
    comp = Compensation("pca")
    th = Conditions(0.0, (0.0,) * len(LAGS_H), 10.0, 0.0, math.inf)
    for row in F[:300]:
        comp.add(th, {k: (float(v), math.nan) for k, v in zip(modes, row, strict=True)})
    comp.fit(tuple(modes))
    assert comp.pca is not None and len(comp.pca.components) == 1
    healthy = [
        comp.scores(th, {k: (float(v), math.nan) for k, v in zip(modes, row, strict=True)}) for row in F[300:]
    ]
    zs = np.array([[s[k].z for k in modes] for s in healthy])
    assert np.all(np.abs(np.median(zs, axis=0)) < 0.3) and np.all(np.std(zs, axis=0) < 1.5)
    scoured = F[350].copy()
    scoured[1] *= 0.98  # an abutment mode drops 2 %, the others stay: not the temperature's direction
    s = comp.scores(th, {k: (float(v), math.nan) for k, v in zip(modes, scoured, strict=True)})
    assert s["S1/M4"].z < -10


def _estimates(freqs: dict[str, float]) -> list[ModalEstimate | None]:
    return [
        ModalEstimate(freqs[m.mode], 0.02, 1.0, "pencil", 1e-4 * freqs[m.mode]) if m.mode in freqs else None
        for m in PLAN
    ]


def test_a_compensated_locator_suspends_its_alarm_while_the_ground_may_be_frozen() -> None:
    ref = design_frequencies_hz()
    comp = Compensation("hinge-lag")
    loc = Locator(ref, LocatorConfig(baseline_passes=20), compensation=comp)
    rng = np.random.default_rng(6)
    lagged = lambda t: (t,) * len(LAGS_H)  # noqa: E731
    frozen = Conditions(0.0, lagged(-3.0), -3.0, 12.0, 0.0)
    r = loc.decide(_estimates(ref), frozen)
    assert r.learning and "frozen" in r.undecided and loc.windows_learnt == 0  # not trained on
    for i in range(20):
        temp = float(rng.uniform(0, 20))
        f = {m: v * (1 - 0.001 * (temp - 10)) * (1 + rng.normal(0, 1e-4)) for m, v in ref.items()}
        loc.decide(_estimates(f), Conditions(1 + i, lagged(temp), temp, 0.0, math.inf))
    assert not loc.learning() and comp.fitted and comp.skipped_frost == 1
    drop = {m: v * (0.99 if m == "M1" else 1.0) for m, v in ref.items()}
    alarm = loc.decide(_estimates(drop), Conditions(30, lagged(10.0), 10.0, 0.0, math.inf))
    assert alarm.alarm
    loc.reset_persistence()
    held = loc.decide(_estimates(drop), Conditions(31, lagged(10.0), 10.0, 5.0, 0.0))
    assert not held.alarm and "suspended" in held.undecided
    with pytest.raises(ValueError, match="conditions"):
        loc.decide(_estimates(drop))


def test_reading_pairs_feed_in_time_order_and_drop_what_comes_late() -> None:
    from locator_node.compensate import ReadingPairs

    pairs, direct = ReadingPairs(), Thermometers()
    rng = np.random.default_rng(3)
    stamps = np.arange(0.0, 2.0, 1.0 / 144)
    air, deck = 10 + rng.normal(0, 2, stamps.size), 12 + rng.normal(0, 2, stamps.size)
    for k, t in enumerate(stamps):  # deck arrives before air for odd stamps: order within a stamp is free
        first, second = (
            (("deck", deck[k]), ("air", air[k])) if k % 2 else (("air", air[k]), ("deck", deck[k]))
        )
        pairs.add(first[0], t, first[1])
        pairs.add(second[0], t, second[1])
        direct.add(t, air[k], deck[k])
    got = pairs.conditions(stamps[-1])
    assert got == direct.conditions(stamps[-1])  # the same EMAs and frost index, to the bit
    # a window asks at t: readings stamped after it wait for the next window
    p2 = ReadingPairs()
    for name, t, v in (("air", 0.0, 1.0), ("deck", 0.0, 2.0), ("air", 0.5, 3.0), ("deck", 0.5, 4.0)):
        p2.add(name, t, v)
    c = p2.conditions(0.25)
    assert c is not None and c.air_c == 1.0 and p2.thermometers.last_time_days == 0.0
    # a lone air reading at 0.6 is passed over once 0.7's pair is fed; one older than that is late
    p2.add("air", 0.6, 9.0)
    p2.add("air", 0.7, 5.0)
    p2.add("deck", 0.7, 6.0)
    c = p2.conditions(1.0)
    assert c is not None and c.air_c == 5.0 and not p2.pending
    p2.add("deck", 0.6, 1.0)
    assert p2.late == 1 and not p2.pending


def test_a_saved_compensation_refits_to_the_same_scores() -> None:
    conds, _ = _series(120, 4)
    i8 = LAGS_H.index(8.0)
    rng = np.random.default_rng(5)
    comp = Compensation("hinge-lag")
    for c in conds:
        f = 1.43 - 0.0009 * c.deck_lagged_c[i8] + rng.normal(0, 2e-4)
        comp.add(c, {"S2/M1": (f, 2e-4), "S4/M6": (7.9 + 0.004 * c.deck_lagged_c[0], 1e-3)})
    comp.fit(("S2/M1", "S4/M6"))
    again = Compensation.from_json(json.loads(json.dumps(comp.to_json())))
    assert not again.fitted and len(again.rows) == len(comp.rows)
    again.fit(("S2/M1", "S4/M6"))
    probe = conds[7]
    values = {"S2/M1": (1.42, 2e-4), "S4/M6": (7.95, 1e-3)}
    assert again.scores(probe, values) == comp.scores(probe, values)
    assert comp.to_json()["fit"]["hinge_lag"]["S2/M1"]["scale_hz"] == pytest.approx(2e-4, rel=0.2)
    with pytest.raises(ValueError, match="not a saved compensation"):
        Compensation.from_json({"model": "hinge-lag", "rows": [[{"time_days": 0}, {}]]})
