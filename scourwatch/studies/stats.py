"""A study's statistics and verdicts: location rates per depth with their 95 % intervals, depth
errors, ±1σ coverage, departures, method comparisons over seeds, the targets each figure is held to."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.stats

from bridge_model.names import SENSOR_NAMES, SUPPORTS
from locator_node.locate import PLAN, Locator, LocatorConfig
from scour_sim_node.config import PassSpec
from scour_sim_node.vbi import Pass
from scourwatch.studies.decisions import CONTINUOUS_BINS_M, Outcome
from scourwatch.studies.study import DESIGN_TRUTH, FS, Job, JobResult, Truth, design_frequencies_hz


def _depth_stats(errors: list[tuple[float, float]]) -> dict[str, float]:
    """Unclipped depth error (estimate − truth, m) and the coverage of the reported ±1σ."""
    if not errors:
        return {"n": 0}
    e = np.array([x for x, _ in errors])
    sg = np.array([y for _, y in errors])
    a = np.abs(e)
    return {
        "n": int(e.size),
        "rmse_m": float(np.sqrt(np.mean(e**2))),
        "bias_m": float(np.mean(e)),
        "median_abs_m": float(np.median(a)),
        "p90_abs_m": float(np.percentile(a, 90)),
        "within_0.25m": float(np.mean(a <= 0.25)),
        "coverage_1sigma": float(np.mean(a <= np.nan_to_num(sg))),
    }


def summary(outcomes: list[Outcome]) -> dict[str, Any]:
    """The numbers the issues ask for: detection per depth and location, false alarms, depth error."""
    by: dict[str, dict[str, list[bool]]] = {}
    cont: dict[str, list[bool]] = {}
    mixed: list[bool] = []
    healthy = [o for o in outcomes if o.job.location == "none" and o.location != "error"]
    for o in outcomes:
        if o.job.location == "none" or o.location == "error":
            continue
        scoured = {d for d in o.job.depths_m if d > 0}
        if len(scoured) > 1:
            mixed.append(o.correct)  # several supports at different depths: reported apart
            continue
        d = scoured.pop()
        if o.job.continuous:
            for lo, hi in CONTINUOUS_BINS_M:
                if lo <= d < hi or (hi == CONTINUOUS_BINS_M[-1][1] and d == hi):
                    cont.setdefault(f"{lo:g}–{hi:g} m", []).append(o.correct)
            cont.setdefault("all", []).append(o.correct)
            continue
        by.setdefault(f"{d:g}", {}).setdefault(o.job.location, []).append(o.correct)
    errors: dict[str, list[tuple[float, float]]] = {"all": []}
    for o in outcomes:
        if o.correct and o.job.location != "none":
            for s, d in zip(SUPPORTS, o.job.depths_m, strict=True):
                if d > 0:
                    pair = (o.depths_m.get(s, 0.0) - d, o.depth_sigma_m.get(s, math.nan))
                    errors["all"].append(pair)
                    errors.setdefault(o.job.truth[4], []).append(pair)
    rates = {
        d: {
            loc: {"n": len(v), "located": int(sum(v)), "rate": sum(v) / len(v)}
            for loc, v in sorted(m.items())
        }
        for d, m in sorted(by.items(), key=lambda kv: float(kv[0]))
    }
    per_depth = {
        d: {
            "n": sum(x["n"] for x in m.values()),
            "rate": sum(x["located"] for x in m.values()) / max(1, sum(x["n"] for x in m.values())),
        }
        for d, m in rates.items()
    }
    stats = _depth_stats(errors["all"])
    pier05 = [o.located_without_m6 for o in outcomes if o.located_without_m6 is not None]
    pier05_with = [o.correct for o in outcomes if o.located_without_m6 is not None]
    fa = sum(o.location != "none" for o in healthy)
    fa_lo, fa_hi = clopper_pearson(fa, len(healthy)) if healthy else (math.nan, math.nan)
    alerts = [o for o in outcomes if o.alerted]
    wrong = sum(o.names_unscoured for o in alerts)
    wrong_ci = clopper_pearson(wrong, len(alerts)) if alerts else (math.nan, math.nan)
    return {
        "alerts": len(alerts),
        "alerts_naming_unscoured": wrong,
        "alerts_naming_unscoured_ci95": list(wrong_ci),
        "alerts_undetermined": sum(o.location == "undetermined" for o in alerts),
        "test_passes": len(outcomes),
        "errors": sum(o.location == "error" for o in outcomes),
        "healthy_passes": len(healthy),
        "false_alarms": fa,
        "false_alarm_rate": fa / max(1, len(healthy)),
        "false_alarm_ci95": [fa_lo, fa_hi],
        "located": rates,
        "located_per_depth": per_depth,
        "located_continuous": {
            k: {"n": len(cont[k]), "located": int(sum(cont[k])), "rate": sum(cont[k]) / len(cont[k])}
            for k in [f"{lo:g}–{hi:g} m" for lo, hi in CONTINUOUS_BINS_M] + ["all"]
            if k in cont
        },
        "mixed_depths": {
            "n": len(mixed),
            "located": int(sum(mixed)),
            "rate": sum(mixed) / max(1, len(mixed)),
        },
        "pier_0.5m_with_and_without_M6": {
            "n": len(pier05),
            "with_M6": int(sum(pier05_with)),
            "without_M6": int(sum(pier05)),
        },
        "depth_error": {k: _depth_stats(v) for k, v in errors.items()},
        "depth_within_0.25m": stats.get("within_0.25m", math.nan),
        "depth_abs_error_median_m": stats.get("median_abs_m", math.nan),
        "depth_cases": stats["n"],
    }


def departure_spread(results: list[JobResult]) -> dict[str, float]:
    """Detected − true departure time over every pass and sensor, s: the distribution the README
    quotes (percentiles), and the share of sensor windows with a departure found."""
    e = np.array([v for r in results if not r.error for v in r.departure_error_s.values()])
    windows = sum(len(SENSOR_NAMES) for r in results if not r.error)
    if not e.size:
        return {"n": 0, "found_share": 0.0}
    p = np.percentile(e, [1, 5, 50, 95, 99])
    return {
        "n": int(e.size),
        "found_share": float(e.size / max(1, windows)),
        "min_s": float(e.min()),
        "p1_s": float(p[0]),
        "p5_s": float(p[1]),
        "median_s": float(p[2]),
        "p95_s": float(p[3]),
        "p99_s": float(p[4]),
        "max_s": float(e.max()),
    }


DEPARTURE_TOLERANCE_S = 0.3
"""A departure dated within this of the truth counts as found (issue 13)."""


DEPARTURE_FOUND_MIN = 0.95
"""Share of passes whose departure must be found within the tolerance at 25 µg/√Hz (issue 13)."""


def departure_detection(results: list[JobResult]) -> dict[str, Any]:
    """Per pass: the accelerometers' departure (the locator's median over the sensors that found
    one), the axle detector's, and each sensor's own — found at all, within ±0.3 s, the errors."""
    rs = [r for r in results if not r.error]

    def stats(errors: list[float | None]) -> dict[str, float]:
        e = np.array([x for x in errors if x is not None], dtype=float)
        n = len(errors)
        within = int(np.sum(np.abs(e) <= DEPARTURE_TOLERANCE_S))
        return {
            "n": n,
            "found": int(e.size),
            "within_tolerance": within,
            "within_share": within / max(1, n),
            "median_s": float(np.median(e)) if e.size else math.nan,
            "p95_abs_s": float(np.percentile(np.abs(e), 95)) if e.size else math.nan,
        }

    return {
        "tolerance_s": DEPARTURE_TOLERANCE_S,
        "accelerometers": stats([r.fused_departure_error_s for r in rs]),
        "axle": stats([r.axle_departure_error_s for r in rs]),
        "per_sensor": {s: stats([r.departure_error_s.get(s) for r in rs]) for s in SENSOR_NAMES},
    }


METHODS = ("pencil", "ssi", "fft", "fft_plain")


@lru_cache(maxsize=64)
def clean_truth(truth: Truth = DESIGN_TRUTH) -> tuple[float, ...]:
    """Each tracked mode's frequency in one bridge's simulated signal itself: the pencil on a
    noise-free healthy pass from the true departure (the integrator's own period elongation
    included), searched with the learning bands."""
    job = Job(0, "baseline", 60.0, "A", 1.0, 10.0, 0, "none", (0.0, 0.0, 0.0), truth=truth)
    p = Pass(PassSpec(60.0, "A", 0), bridge=job.bridge_config)
    r = p.run()
    i0 = int(np.ceil(r.departure_time * FS))
    windows = {s.name: r.accel[i0:, j] for j, s in enumerate(p.sim.sensors)}
    found = Locator(design_frequencies_hz(), LocatorConfig()).identify_all(windows, FS)
    return tuple(math.nan if e is None else e.frequency_hz for e in found)


def scatter_table(results: list[JobResult]) -> dict[str, dict[str, float]]:
    """Per tracked mode and method on the healthy test windows: scatter (std) and RMS error against
    the noise-free truth of each pass's own bridge, both % of it. RMS error is the fair measure
    for plain FFT peaks, which land on the same bin every time (no scatter) yet up to half a bin off."""

    healthy = [r for r in results if not r.error and r.job.location == "none" and r.job.role == "test"]
    truths = {r.job.truth: clean_truth(r.job.truth) for r in healthy}
    design = clean_truth(DESIGN_TRUTH)
    table: dict[str, dict[str, float]] = {}
    for k, m in enumerate(PLAN):
        row: dict[str, float] = {
            "truth_hz": design[k] if len(truths) != 1 else next(iter(truths.values()))[k]
        }
        for method in METHODS:
            v = np.array(
                [
                    (e.frequency_hz - truths[r.job.truth][k]) / truths[r.job.truth][k]
                    for r in healthy
                    if method in r.estimates and (e := r.estimates[method][k]) is not None
                ]
            )
            ok = v.size > 2
            row[method] = float(100 * np.std(v, ddof=1)) if ok else math.nan
            row[f"{method}_rmse"] = float(100 * np.sqrt(np.mean(v**2))) if ok else math.nan
            row[f"{method}_n"] = int(v.size)
        table[f"{m.mode}@{m.sensor}"] = row
    return table


# -- verdicts ------------------------------------------------------------------------------------
LOCATED_TARGETS: dict[str, float] = {"5": 1.0, "1": 0.99, "0.5": 0.95}
"""Located share wanted per depth (issue 6), on the design model."""


RANDOM_LOCATED_TARGETS: dict[str, float] = {"1": 0.95, "0.5": 0.85}
"""Located share wanted per depth when the field is not the model (issue 12)."""


DEPTH_RMSE_MAX_M: dict[str, float] = {"original": 0.3, "all": 0.6}
"""Unclipped depth RMSE wanted (issue 12): the original profile, and over both."""


COVERAGE_1SIGMA: tuple[float, float] = (0.60, 0.75)
"""Share of located depths within their reported ±1σ (a Gaussian gives 68 %)."""


FALSE_ALARM_MAX = 0.01


WRONG_SUPPORT_MAX = 0.01
"""Most alerts that may name a support that is not scoured (the worst failure: an inspector sent to
the wrong support)."""
"""Largest observed false-alarm share of the healthy test passes."""


DEPTH_WITHIN_MIN = 0.9
"""Least share of located supports whose depth is within ±0.25 m."""


FFT_RMSE_RATIO_MIN = 10.0
"""The pencil's RMS error at least this many times below plain FFT peak picking's."""


SSI_SCATTER_RATIO_MAX = 2.0
"""The pencil's scatter at most this many times pyoma2 SSI-cov's."""


DECIDING = ("M1@S2", "M4@S1", "M5@S3", "M6@S4")
"""The observations the locator decides with (the other M1s are fallbacks)."""


@dataclass(frozen=True)
class Verdict:
    target: str
    wanted: str
    measured: str
    met: bool | None
    """None: reported, not a target."""
    undecided: str = ""
    """Set when the point estimate misses the target but the passes cannot tell (the target lies
    inside the 95 % interval): the verdict is 'too few passes', not 'no'."""


def _rate_verdict(target: str, want: float, k: int, n: int, measured: str, at_most: bool = False) -> Verdict:
    """A target on a binomial rate (k of n): at least ``want`` (or at most, ``at_most``)."""
    rate = k / n
    met = rate <= want if at_most else rate >= want
    lo, hi = clopper_pearson(k, n)
    wanted = f"{'≤' if at_most else '≥'} {100 * want:g} %"
    if not met and lo <= want <= hi:
        return Verdict(
            target, wanted, measured, False, f"too few to tell: 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %"
        )
    return Verdict(target, wanted, measured, met)


def _method_ratios(
    table: dict[str, dict[str, float]],
) -> tuple[list[tuple[float, str]], list[tuple[float, str]]]:
    """Per deciding mode: plain FFT's RMSE over the pencil's, and the pencil's scatter over SSI's."""
    decided = {k: row for k, row in table.items() if k in DECIDING}
    fft = [(row["fft_plain_rmse"] / row["pencil_rmse"], k) for k, row in decided.items()]
    ssi = [(row["pencil"] / row["ssi"], k) for k, row in decided.items()]
    return [x for x in fft if math.isfinite(x[0])], [x for x in ssi if math.isfinite(x[0])]


def _over_seeds(worst: dict[int, tuple[float, str]], fmt: str) -> str:
    """'worst 6.5× (M6@S4) on seed 5102; over seeds 5101, 5102, 5103: 6.5–12.3×'."""
    seeds = sorted(worst)
    values = [worst[s][0] for s in seeds]
    spread = f"{min(values):{fmt}}–{max(values):{fmt}}×"
    return (
        f"over seeds {', '.join(map(str, seeds))}: {spread} (worst mode per seed: "
        + ", ".join(f"{worst[s][0]:{fmt}}× {worst[s][1]}" for s in seeds)
        + ")"
    )


def verdicts(
    summ: dict[str, Any],
    table: dict[str, dict[str, float]],
    truth: str = "design",
    other_tables: dict[int, dict[str, dict[str, float]]] | None = None,
    seed: int = 0,
) -> list[Verdict]:
    """Each target of the study judged on its numbers (``summary``, ``scatter_table``); the method
    comparisons over this seed and ``other_tables`` (other seeds' scatter tables) together."""
    out = []
    for d, want in (RANDOM_LOCATED_TARGETS if truth == "random" else LOCATED_TARGETS).items():
        got = summ["located_per_depth"].get(d)
        if got:
            k = round(got["rate"] * got["n"])
            out.append(
                _rate_verdict(
                    f"{d} m located", want, k, got["n"], f"{100 * got['rate']:.1f} % ({k}/{got['n']})"
                )
            )
    out += _wrong_support_verdict(summ)
    mx = summ["mixed_depths"]
    if mx["n"]:
        out.append(
            Verdict(
                "several supports at different depths (beyond the issue's cases)",
                "–",
                f"{100 * mx['rate']:.1f} % ({mx['located']}/{mx['n']})",
                None,
            )
        )
    fa_k, fa_n = summ["false_alarms"], summ["healthy_passes"]
    if fa_n:
        lo, hi = clopper_pearson(fa_k, fa_n)
        measured = (
            f"{100 * summ['false_alarm_rate']:.1f} % ({fa_k}/{fa_n}; 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %)"
        )
        out.append(_rate_verdict("false alarms", FALSE_ALARM_MAX, fa_k, fa_n, measured, at_most=True))
    cont = summ.get("located_continuous", {}).get("all")
    if cont:
        out.append(
            Verdict(
                "continuous depths U(0.25, 5) m located",
                "–",
                f"{100 * cont['rate']:.1f} % ({cont['located']}/{cont['n']})",
                None,
            )
        )
    if truth == "random":
        for profile, want in DEPTH_RMSE_MAX_M.items():
            st = summ["depth_error"].get(profile, {"n": 0})
            if st["n"]:
                which = "both profiles" if profile == "all" else f"{profile} profile"
                out.append(
                    Verdict(
                        f"depth RMSE, unclipped ({which})",
                        f"≤ {want:g} m",
                        f"{st['rmse_m']:.3f} m over {st['n']} supports (median |e| "
                        f"{st['median_abs_m']:.3f}, 90th pct {st['p90_abs_m']:.3f} m)",
                        st["rmse_m"] <= want,
                    )
                )
        st = summ["depth_error"]["all"]
        if st["n"]:
            lo, hi = COVERAGE_1SIGMA
            out.append(
                Verdict(
                    "located depths within their reported ±1σ",
                    f"{100 * lo:g}–{100 * hi:g} %",
                    f"{100 * st['coverage_1sigma']:.1f} % of {st['n']}",
                    lo <= st["coverage_1sigma"] <= hi,
                )
            )
    if summ["depth_cases"] and truth == "design":
        dw, nd = summ["depth_within_0.25m"], summ["depth_cases"]
        measured = (
            f"{100 * dw:.1f} % of {nd} supports (median error {summ['depth_abs_error_median_m']:.3f} m)"
        )
        out.append(_rate_verdict("depth within ±0.25 m", DEPTH_WITHIN_MIN, round(dw * nd), nd, measured))
    return out + _method_verdicts({seed: table, **(other_tables or {})})


def _wrong_support_verdict(summ: dict[str, Any]) -> list[Verdict]:
    """The share of alerts that named a support that was not scoured (the worst failure)."""
    n_alerts = summ.get("alerts", 0)
    if not n_alerts:
        return []
    k = summ["alerts_naming_unscoured"]
    lo, hi = summ["alerts_naming_unscoured_ci95"]
    measured = (
        f"{100 * k / n_alerts:.1f} % ({k}/{n_alerts}; 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %;"
        f" {summ['alerts_undetermined']} alerts undetermined)"
    )
    target = "alerts naming an unscoured support"
    return [_rate_verdict(target, WRONG_SUPPORT_MAX, k, n_alerts, measured, at_most=True)]


def _method_verdicts(tables: dict[int, dict[str, dict[str, float]]]) -> list[Verdict]:
    """The pencil against plain FFT and SSI-cov, judged on the worst mode of every seed's table."""
    out = []
    ratios = {s: _method_ratios(t) for s, t in tables.items()}
    modes = ", ".join(DECIDING)
    fft_worst = {s: min(f) for s, (f, _) in ratios.items() if f}
    ssi_worst = {s: max(x) for s, (_, x) in ratios.items() if x}
    if fft_worst:
        out.append(
            Verdict(
                f"pencil error ≥ {FFT_RMSE_RATIO_MIN:g}× below plain FFT peak picking (RMSE)",
                modes,
                _over_seeds(fft_worst, ".1f"),
                min(v for v, _ in fft_worst.values()) >= FFT_RMSE_RATIO_MIN,
            )
        )
    if ssi_worst:
        out.append(
            Verdict(
                f"pencil scatter within {SSI_SCATTER_RATIO_MAX:g}× of pyoma2 SSI-cov's",
                modes,
                _over_seeds(ssi_worst, ".2f") + " of SSI's",
                max(v for v, _ in ssi_worst.values()) <= SSI_SCATTER_RATIO_MAX,
            )
        )
    return out


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval of k successes in n."""
    if n == 0:
        return math.nan, math.nan
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(scipy.stats.beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(scipy.stats.beta.ppf(1 - a, k + 1, n - k))
    return lo, hi
