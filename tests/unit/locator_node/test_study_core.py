"""Issue 6 cores: stabilised identification, calibrated alarm rule, FE inversion for location and depth."""

import math

import numpy as np
import pytest
import scipy.stats

from bridge_model.config import BridgeConfig, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise
from locator_node.baseline import Baseline, threshold
from locator_node.depth import Observation, ShiftModel, invert
from locator_node.identify import free_decay_mode, matrix_pencil

FS = 1000.0


def decay(t, f, zeta, amp=1.0, phase=0.0):
    w = 2 * np.pi * f
    return amp * np.exp(-zeta * w * t) * np.cos(w * np.sqrt(1 - zeta**2) * t + phase)


def test_two_local_modes_frequency_damping_and_own_sigma():
    """M3-like (7.73 Hz, ζ 2.5 %) beside an M4-like (12.1 Hz, ζ 3.6 %) at 10 % noise RMS: over 60
    noise draws the pencil's M4 bias < 0.05 %, scatter < 0.3 %, ζ within 0.005, and its own σ
    is the right size (spread / median σ within 0.5–3)."""
    t = np.arange(3000) / FS
    clean = decay(t, 7.73, 0.025, 0.8, 0.4) + decay(t, 12.1, 0.036)
    f, z, s = [], [], []
    for seed in range(60):
        x = clean + np.random.default_rng(seed).normal(0, 0.1 * clean.std(), t.size)
        e = free_decay_mode(x, FS, (8.5, 12.6), 1.5, 250.0)
        assert e is not None
        f.append(e.frequency_hz)
        z.append(e.damping_ratio)
        s.append(e.sigma_hz)
    f = np.array(f)
    assert abs(np.mean(f) / 12.1 - 1) < 5e-4
    assert np.std(f) / 12.1 < 3e-3
    assert abs(np.median(z) - 0.036) < 0.005
    assert 0.5 < np.std(f) / np.median(s) < 3.0


def test_two_modes_one_fft_bin_apart_resolved_with_damping():
    """1.43 and 1.43 + 1/32 Hz, ζ 0.5 % and 0.8 %: the pencil resolves both (f within 2 mHz,
    ζ within 0.002); the stabilised estimator, given each mode's half of the band, too."""
    t = np.arange(32_000) / FS
    f1, f2 = 1.43, 1.43 + 1 / 32
    x = decay(t, f1, 0.005) + 0.7 * decay(t, f2, 0.008, phase=1.0)
    x += np.random.default_rng(0).normal(0, 0.05 * x.std(), x.size)
    poles, _ = matrix_pencil(x[::25], FS / 25, order=8)
    near = lambda f: min(poles, key=lambda p: abs(p.frequency_hz - f))  # noqa: E731
    assert abs(near(f1).frequency_hz - f1) < 2e-3 and abs(near(f2).frequency_hz - f2) < 2e-3
    assert abs(near(f1).damping_ratio - 0.005) < 2e-3 and abs(near(f2).damping_ratio - 0.008) < 2e-3
    mid = (f1 + f2) / 2
    a = free_decay_mode(x, FS, (1.3, mid), 32.0, 20.0, (8, 10, 12))
    b = free_decay_mode(x, FS, (mid, 1.6), 32.0, 20.0, (8, 10, 12))
    assert a is not None and b is not None
    assert abs(a.frequency_hz - f1) < 2e-3 and abs(b.frequency_hz - f2) < 2e-3


def test_unstable_or_bad_input_gives_no_estimate():
    """NaN samples give nothing; pure noise rarely gives an estimate and, when it does, one that
    explains little of the window (measured: 6 of 40 seeds, quality 0.12–0.17), whereas a real
    decay at the same noise level is explained almost entirely (the control)."""
    assert free_decay_mode(np.full(3000, np.nan), FS, (8, 12), 1.5, 250.0) is None
    t = np.arange(3000) / FS
    qualities = []
    for seed in range(40):
        noise = np.random.default_rng(seed).normal(size=3000)
        e = free_decay_mode(noise, FS, (8, 12), 1.5, 250.0)
        if e is not None:
            qualities.append(e.quality)
        if seed == 0:
            mode = free_decay_mode(20 * decay(t, 10.0, 0.03) + noise, FS, (8, 12), 1.5, 250.0)
            assert mode is not None and mode.quality > 0.9
            assert mode.frequency_hz == pytest.approx(10.0, rel=2e-3)
    assert len(qualities) <= 10 and max(qualities, default=0.0) < 0.25
    with pytest.raises(ValueError, match="band"):
        free_decay_mode(noise, FS, (12, 8), 1.5, 250.0)


def test_band_without_a_mode_rarely_gives_an_estimate():
    """Strong modes below and above the band, only noise inside it (5 % RMS): damping stability
    across orders rejects most of the noise poles that frequency stability alone let through
    (measured: 4 of 40 noise draws yield an estimate with it, 12 of 40 without)."""
    t = np.arange(1501) / FS
    clean = decay(t, 5.61, 0.02, 0.4) + decay(t, 23.1, 0.09, 1.2, 0.5)
    found = 0
    for seed in range(40):
        x = clean + np.random.default_rng(seed).normal(0, 0.05 * clean.std(), t.size)
        found += free_decay_mode(x, FS, (11.2, 16.3), 1.5, 250.0) is not None
    assert found <= 6


def test_study_worst_healthy_m6_window_is_not_misread():
    """The seed-1 study's healthy pass 517 (77 km/h, road C, SNR 12) barely excites M6. Searched in
    the learning band (±30 % of the design model) the pencil takes a pole at ≈ 17.3 Hz (+8.5 %);
    when learning ends the baseline drops it (more than 5 % from the median of the healthy
    windows), and in the learnt band (0.7–1.02 × the baseline) the window gives no estimate."""
    from locator_node.baseline import Baseline
    from locator_node.locate import PLAN, Locator, LocatorConfig
    from scour_sim_node.config import PassSpec
    from scour_sim_node.vbi import Pass
    from scourwatch.studies.study import design_frequencies_hz
    from sensor_nodes.offline import sensor_windows

    p = Pass(PassSpec(77.13, "C", 472163426, mass_factor=0.82))
    r = p.run()
    w = sensor_windows(r.accel, [s.name for s in p.sim.sensors], 12.03, 472163426, FS)["S4"].window
    assert w is not None
    m6 = next(m for m in PLAN if m.mode == "M6")
    design = design_frequencies_hz()
    wide = Locator(design, LocatorConfig()).identify(m6, w, FS)
    assert wide is not None and wide.frequency_hz / 15.945 - 1 > 0.05
    base = Baseline()
    for k in range(9):
        base.add("S4", "M6", 15.945 + 0.01 * (k - 4), 0.02)
    base.add("S4", "M6", wide.frequency_hz, wide.sigma_hz)
    learnt = Locator(design, LocatorConfig(baseline_passes=10, update_model=False), base)
    assert learnt.screened == {"M6@S4": [wide.frequency_hz]}
    assert learnt.learnt_hz is not None and learnt.learnt_hz["M6"] == pytest.approx(15.945, rel=1e-6)
    assert learnt.identify(m6, w, FS) is None


@pytest.mark.parametrize("persist", [1, 2])
def test_alarm_false_alarm_rate_matches_target(persist):
    """Synthetic healthy data (heteroscedastic Gaussian, σ known up to scale): the share of healthy
    decisions that alarm on any of 4 modes matches the 5 % target within 3 binomial σ."""
    rng = np.random.default_rng(7)
    target, n_base, trials, modes = 0.05, 20, 3000, 4
    alarms = 0
    for _ in range(trials):
        b = Baseline()
        scale = rng.uniform(0.5, 2.0)
        for m in range(modes):
            for _ in range(n_base):
                s = rng.uniform(0.5, 3.0) * 1e-3
                b.add("S", f"M{m}", 10.0 + scale * s * rng.standard_normal(), s)
        z_star = threshold(target, modes, n_base - 1, persist)
        hit = True
        for _ in range(persist):
            any_mode = False
            for m in range(modes):
                s = rng.uniform(0.5, 3.0) * 1e-3
                sc = b.score("S", f"M{m}", 10.0 + scale * s * rng.standard_normal(), s)
                any_mode |= sc.z < -z_star
            hit &= any_mode
        alarms += hit
    rate = alarms / trials
    assert abs(rate - target) < 3 * math.sqrt(target * (1 - target) / trials), rate


def test_threshold_rejects_bad_rates():
    with pytest.raises(ValueError, match="false_alarm_rate"):
        threshold(0.0, 4, 10)
    assert threshold(0.01, 4, 29) > threshold(0.01, 1, 29) > threshold(0.05, 1, 29)


@pytest.fixture(scope="module")
def shift_model():
    return ShiftModel()


def test_shift_model_equals_dense_eigen_solve(shift_model):
    """The inversion's sparse Lanczos frequencies equal the dense FE solve (Table 4 path) to 1e-6."""
    for state in [(0.0, 0.0, 0.0), (5.0, 0.0, 0.0), (0.0, 0.5, 0.0), (1.0, 2.0, 5.0)]:
        dense = summarise(assemble(BridgeConfig(), ScourState(*state))).frequencies_hz
        sparse = shift_model._frequencies(state)
        for m, f in dense.items():
            assert sparse[m] == pytest.approx(f, rel=1e-6), (state, m)


PENALTY = float(scipy.stats.chi2.isf(0.001, 1))
"""The locator's charge per scoured support at its default 0.1 % false-alarm rate."""


@pytest.mark.parametrize(
    "truth",
    [(0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.0, 0.5), (1.0, 0.0, 2.0), (5.0, 5.0, 5.0), (0.0, 1.3, 0.0),
     (2.7, 0.0, 0.0), (0.0, 0.0, 0.665)],
)  # fmt: skip
def test_inversion_recovers_support_and_depth(shift_model, truth):
    """FE shifts of a state plus noise of the study's σ (M1 0.01 %, M4 0.3 %, M5 0.15 %, M6 0.06 %):
    the inversion names the scoured supports and each depth within ±0.25 m, σ < 0.25 m — on the
    grid and between it (any depth)."""
    sigma = {"M1": 0.01, "M4": 0.3, "M5": 0.15, "M6": 0.06}
    rng = np.random.default_rng(11)
    pred = shift_model.shifts(truth)
    obs = {m: Observation(pred[m] + s * rng.standard_normal(), s) for m, s in sigma.items()}
    inv = invert(shift_model, obs, penalty=PENALTY)
    assert inv.supports == [s for s, d in zip(("lhs", "pier", "rhs"), truth, strict=True) if d > 0]
    for s, d in zip(("lhs", "pier", "rhs"), truth, strict=True):
        assert inv.depths_m[s] == pytest.approx(d, abs=0.25)
        if d > 0:
            assert 0 < inv.sigma_m[s] < 0.25
    assert 0.5 < inv.confidence <= 1.0


def test_inversion_under_both_soil_conventions_carries_the_choice_in_sigma():
    """Data from a re-based bridge (0.665 m at the RHS abutment): the design-convention model alone
    cannot explain it (fit χ² far above its dof), both candidates together name the support, put the
    depth within 0.1 m and weigh the conventions by their fit."""
    from bridge_model.config import Factors

    rebased = ShiftModel(BridgeConfig().with_factors(Factors(soil_profile="rebased")))
    original = ShiftModel()
    sigma = {"M1": 0.01, "M4": 0.3, "M5": 0.15, "M6": 0.06}
    pred = rebased.shifts((0.0, 0.0, 0.665))
    obs = {m: Observation(pred[m], s) for m, s in sigma.items()}
    alone = invert(original, obs, penalty=PENALTY)
    both = invert([original, rebased], obs, penalty=PENALTY)
    assert alone.chi2_fit > 20.0
    assert both.supports == ["rhs"] and both.chi2_fit < 1.0
    assert both.depths_m["rhs"] == pytest.approx(0.665, abs=0.1)
    assert 0 < both.sigma_m["rhs"] < 0.25


def test_locator_config_validates_the_alarm_rule():
    from locator_node.locate import LocatorConfig

    for bad in ({"alarm_modes": ("M9",)}, {"alarm_modes": ()}, {"false_alarm_rate": 1.5}, {"persist": 0},
                {"baseline_passes": 1}):  # fmt: skip
        with pytest.raises(ValueError):
            LocatorConfig(**bad)


def _taught_locator(sigma: dict[str, float], n: int = 6, seed: int = 4):
    """A locator whose baseline holds ``n`` healthy windows per tracked mode at the design
    frequencies, each with the relative σ of ``sigma`` (per mode)."""
    from locator_node.identify import ModalEstimate
    from locator_node.locate import PLAN, Locator, LocatorConfig
    from scourwatch.studies.study import design_frequencies_hz

    ref = design_frequencies_hz()
    loc = Locator(ref, LocatorConfig(baseline_passes=n))
    rng = np.random.default_rng(seed)
    for _ in range(n):
        found = []
        for m in PLAN:
            s = sigma[m.mode] * ref[m.mode]
            found.append(ModalEstimate(ref[m.mode] + s * rng.standard_normal(), 0.03, 0.9, "pencil", s))
        loc.decide(found)
    assert not loc.learning()
    return loc, ref


def _window(loc, ref, shifts: dict[tuple[str, str], float], sigma: dict[str, float], missing=()):
    from locator_node.identify import ModalEstimate

    found = []
    for m in loc.plan:
        if m.sensor in missing or (m.mode, m.sensor) in missing:
            found.append(None)
            continue
        f = ref[m.mode] * (1 + shifts.get((m.mode, m.sensor), 0.0) / 100)
        found.append(ModalEstimate(f, 0.03, 0.9, "pencil", sigma[m.mode] * ref[m.mode]))
    return loc.decide(found)


SIGMA = {"M1": 1e-4, "M2": 5e-4, "M3": 5e-4, "M4": 2e-3, "M5": 2e-3, "M6": 1e-3}


def test_no_m1_means_no_decision_not_a_local_mode_alarm():
    """Issue 18 (seed 23, pass 9): with no M1 at any sensor the alarm used to fall back to the
    local modes, and a wrong pole at S3 (M5 −23 %) became 'rhs 3.9 m'. Now the pass is not decided."""
    loc, ref = _taught_locator(SIGMA)
    no_m1 = tuple(("M1", s) for s in ("S1", "S2", "S3", "S4"))
    res = _window(loc, ref, {("M5", "S3"): -23.2, ("M6", "S4"): -2.95}, SIGMA, missing=no_m1)
    assert res.supports == [] and not res.alarm
    assert "no M1 identified" in res.undecided


def test_shifts_no_scour_state_explains_are_an_identification_problem():
    """M1 down 0.3 % (an alarm), M5 −23 %: RHS scour that deep would lower M1 by ≈ 4 %, so no scour
    state fits them together: no alert, and M5@S3 is named as the suspect — never 'rhs 3.9 m'."""
    loc, ref = _taught_locator(SIGMA)
    m1 = {("M1", s): -0.3 for s in ("S1", "S3", "S4")}
    res = _window(loc, ref, {**m1, ("M5", "S3"): -23.2}, SIGMA, missing=("S2",))
    assert res.alarm and res.supports == []
    assert "no scour state explains" in res.undecided and "suspect M5@S3 -23." in res.undecided
    assert res.fit_chi2 > loc.consistency_limit(res.fit_dof)


def test_consistent_shifts_still_alarm_and_locate_without_s2():
    """The FE shifts of 1 m at the RHS abutment, seen without S2 (M1 from S1, S3, S4): located."""
    from locator_node.depth import ShiftModel

    pred = ShiftModel().shifts((0.0, 0.0, 1.0))
    loc, ref = _taught_locator(SIGMA)
    shifts = {(m, s): pred[m] for m, s in (("M1", "S1"), ("M1", "S3"), ("M1", "S4"), ("M4", "S1"),
                                            ("M5", "S3"), ("M6", "S4"))}  # fmt: skip
    res = _window(loc, ref, shifts, SIGMA, missing=("S2",))
    assert res.supports == ["rhs"] and res.undecided == ""
    assert res.depths_m["rhs"] == pytest.approx(1.0, abs=0.25)
    assert res.fit_chi2 <= loc.consistency_limit(res.fit_dof)


def test_a_local_mode_that_a_moved_neighbour_spoils_is_set_aside_and_the_rest_locate():
    """Issue 18 (scour soak seed 14): 1.5 m at the RHS abutment drops M5 by ≈ 5.7 %, below M4, and
    S1's M4 band caught it (M4 read −2 % for a predicted −0.7 %). No state fits all four, but
    without M4 the rest fit RHS scour, which leaves M4's support unscoured: located, M4 set aside."""
    from locator_node.depth import ShiftModel

    pred = ShiftModel().shifts((0.0, 0.0, 1.5))
    loc, ref = _taught_locator(SIGMA)
    shifts = {("M1", s): pred["M1"] for s in ("S1", "S2", "S3", "S4")}
    shifts |= {("M4", "S1"): -2.5, ("M5", "S3"): pred["M5"], ("M6", "S4"): pred["M6"]}
    res = _window(loc, ref, shifts, SIGMA)
    assert res.supports == ["rhs"] and res.undecided == ""
    assert res.set_aside.startswith("M4@S1 -2.")
    assert res.depths_m["rhs"] == pytest.approx(1.5, abs=0.25)
    # The same spoilt M4 with no M5 to show it is M5's pole: scour is continuous, and −2.5 % of M4
    # is what ≈ 0.35 m at the LHS abutment would do, so the data fit LHS + RHS about as well as
    # LHS + pier. The unscoured LHS abutment must not be named: the alarm stands, its location is
    # undetermined (the first expectation, restored), and no support is named.
    res = _window(loc, ref, shifts, SIGMA, missing=(("M5", "S3"),))
    assert res.alarm and res.supports == [] and res.location == "undetermined", res.depths_m
    assert res.candidates and res.log10_odds < loc.config.location_log10_odds
    assert "location undetermined between" in res.undetermined


def test_a_support_whose_own_local_mode_is_unseen_is_named_only_by_elimination():
    """Issue 18 (scour soak seed 13): 1 m of pier scour, M4 (S1 clipped) and M6 (S4 offline) not
    identified: M1 −2.4 % fits 3 m at the LHS abutment as well as 1 m at the pier, and the alert
    named the LHS abutment. Now the location is undetermined; with M4 seen (unshifted) only the
    pier is left, and it is named."""
    from locator_node.depth import ShiftModel

    pred = ShiftModel().shifts((0.0, 1.0, 0.0))
    loc, ref = _taught_locator(SIGMA)
    shifts = {(m, s): pred[m] for m, s in (("M1", "S1"), ("M1", "S2"), ("M1", "S3"), ("M4", "S1"),
                                            ("M5", "S3"), ("M6", "S4"))}  # fmt: skip
    res = _window(loc, ref, shifts, SIGMA, missing=("S4", ("M4", "S1")))
    assert res.alarm and res.supports == [] and res.location == "undetermined"
    assert res.candidates == [["lhs"], ["pier"]]
    assert "location undetermined: M4 not identified, M6 not identified" in res.undetermined
    # With M6 unseen only M1 sets the depth, and under the re-based soil convention a shallower
    # scour does what 1 m does under the original one: the depth's σ carries that choice. Bounds
    # from the two conventions inverted one at a time: a two-point mixture lies between them and
    # its spread is at most half their distance (plus each fit's own σ, tiny with M1 alone).
    from locator_node.depth import Observation, invert

    res = _window(loc, ref, shifts, SIGMA, missing=("S4",))
    assert res.supports == ["pier"]
    obs = {m: Observation(res.shifts_percent[m], 0.0) for m in res.shifts_percent}
    sig = {m: math.hypot(SIGMA[m] * 100, 0.2 if m != "M1" else 0.0) for m in obs}
    obs = {m: Observation(o.shift_percent, sig[m]) for m, o in obs.items()}
    one = [invert([sm], obs, loc.config.model_error, loc.support_penalty()) for sm in loc.shift_models]
    d = sorted(i.depths_m["pier"] for i in one)
    fit = max(i.sigma_m["pier"] for i in one)
    got, sigma = res.depths_m["pier"], res.depth_sigma_m["pier"]
    assert d[0] - 3 * fit <= got <= d[1] + 3 * fit and d[0] <= 1.0 <= d[1] + 3 * fit, (d, got)
    assert 0.1 < sigma <= (d[1] - d[0]) / 2 + 3 * fit, (d, fit, sigma)
    assert abs(got - 1.0) <= 1.5 * sigma


def test_a_target_that_too_few_passes_cannot_decide_is_not_reported_as_missed():
    """Issue 16: `make study PASSES=20` said "no" for 0.5 m located 2/3 (≥ 95 % wanted): three
    passes cannot tell. A miss whose 95 % interval holds the target is 'too few to tell'; a miss
    that the passes do establish is still 'no'."""
    from scourwatch.studies.stats import verdicts

    summ = {
        "located_per_depth": {"0.5": {"rate": 2 / 3, "n": 3}, "1": {"rate": 0.5, "n": 100}},
        "mixed_depths": {"n": 0},
        "false_alarms": 1,
        "healthy_passes": 5,
        "false_alarm_rate": 0.2,
        "depth_cases": 0,
    }
    by_target = {v.target: v for v in verdicts(summ, {})}
    small = by_target["0.5 m located"]
    assert small.met is False and small.undecided.startswith("too few to tell: 95 % CI 9.4–99.2 %")
    assert by_target["1 m located"].met is False and by_target["1 m located"].undecided == ""
    assert by_target["false alarms"].undecided.startswith("too few to tell")
