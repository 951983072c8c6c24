"""The study's report: report.md with its plots, and results.json with every number in it."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from bridge_model.names import SUPPORTS
from locator_node.locate import PLAN
from scourwatch.studies.decisions import Outcome
from scourwatch.studies.provenance import code_version
from scourwatch.studies.stats import Verdict, clean_truth, departure_spread, scatter_table, summary, verdicts
from scourwatch.studies.study import FIG13_MODES, LOCATIONS, JobResult, StudyConfig, fig13_change
from scourwatch.studies.sweep import SweepPoint


def _plt():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_confusion(outcomes: list[Outcome], path: Path) -> np.ndarray:
    plt = _plt()
    pred_labels = [*LOCATIONS, "undetermined", "error"]
    m = np.zeros((len(LOCATIONS), len(pred_labels)), int)
    for o in outcomes:
        m[LOCATIONS.index(o.job.location), pred_labels.index(o.location)] += 1
    fig, ax = plt.subplots(figsize=(6.2, 4.6))
    ax.imshow(m / np.maximum(m.sum(1, keepdims=True), 1), cmap="Blues", vmin=0, vmax=1)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            if m[i, j]:
                ax.text(j, i, str(m[i, j]), ha="center", va="center", color="k" if i != j else "w")
    ax.set_xticks(range(len(pred_labels)), pred_labels)
    ax.set_yticks(range(len(LOCATIONS)), LOCATIONS)
    ax.set_xlabel("located")
    ax.set_ylabel("true scour location")
    ax.set_title("Confusion matrix (test passes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return m


def plot_detection(summ: dict[str, Any], path: Path) -> None:
    """Location rate per depth and location; a cell without passes says so instead of looking like
    0 %, and each bar carries its pass count."""
    plt = _plt()
    depths = list(summ["located"])
    locs = sorted({loc for d in depths for loc in summ["located"][d]})
    fig, ax = plt.subplots(figsize=(8.5, 3.8))
    w = 0.8 / max(1, len(locs))
    for k, loc in enumerate(locs):
        x = np.arange(len(depths)) + k * w
        cells = [summ["located"][d].get(loc) for d in depths]
        rates = [100 * c["rate"] if c and c["n"] else np.nan for c in cells]
        ax.bar(x, rates, w, label=loc)
        for xi, c, r in zip(x, cells, rates, strict=True):
            label = f"{c['n']}" if c and c["n"] else "no\npasses"
            ax.text(xi, (0 if np.isnan(r) else r) + 1, label, ha="center", va="bottom", fontsize=6)
    ax.set_xticks(np.arange(len(depths)) + 0.4 - w / 2, [f"{d} m" for d in depths])
    ax.set_ylabel("correctly located, %")
    ax.set_xlabel("scour depth (deepest support); numbers: passes per bar")
    ax.set_ylim(0, 112)
    ax.axhline(95, color="grey", lw=0.8, ls="--")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), title="location", title_fontsize=8)
    ax.set_title("Detection and location rate per depth and location")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_depth(outcomes: list[Outcome], path: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 4.4))
    for k, s in enumerate(SUPPORTS):
        t, e, sd = [], [], []
        for o in outcomes:
            d = o.job.depths_m[k]
            if o.correct and d > 0 and s in o.depths_m:
                t.append(d)
                e.append(o.depths_m[s])
                sd.append(o.depth_sigma_m.get(s, 0.0))
        if t:
            jitter = (k - 1) * 0.06
            ax.errorbar(np.array(t) + jitter, e, yerr=sd, fmt="o", ms=3, lw=0.8, label=s)
    ax.plot([0, 5.5], [0, 5.5], "k-", lw=0.6)
    ax.fill_between([0, 5.5], [-0.25, 5.25], [0.25, 5.75], color="grey", alpha=0.2, label="±0.25 m")
    ax.set_xlabel("true depth, m")
    ax.set_ylabel("estimated depth ± 1σ, m")
    ax.legend(fontsize=8)
    ax.set_title("Depth estimate (located passes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_scatter(results: list[JobResult], path: Path) -> None:
    """Each method's error against the noise-free truth per tracked mode, healthy test passes."""
    plt = _plt()
    truth = clean_truth()
    healthy = [r for r in results if not r.error and r.job.location == "none" and r.job.role == "test"]
    fig, axes = plt.subplots(1, len(PLAN), figsize=(2.6 * len(PLAN), 4.0), sharey=False)
    for k, (m, ax) in enumerate(zip(PLAN, axes, strict=True)):
        for j, method in enumerate(("pencil", "ssi", "fft", "fft_plain")):
            v = np.array(
                [
                    e.frequency_hz
                    for r in healthy
                    if method in r.estimates and (e := r.estimates[method][k]) is not None
                ]
            )
            if v.size:
                dev = 100 * (v / truth[k] - 1)
                ax.plot(np.full(v.size, j) + np.linspace(-0.15, 0.15, v.size), dev, ".", ms=3)
        ax.set_xticks(range(4), ["pencil", "SSI", "FFT", "plain"], fontsize=7, rotation=60)
        ax.set_title(f"{m.mode}@{m.sensor}", fontsize=9)
        ax.set_yscale("symlog", linthresh=0.05)
        ax.tick_params(axis="y", labelsize=7)
    axes[0].set_ylabel("error against the noise-free truth, % (symlog)")
    fig.suptitle("Frequency scatter per method on the same healthy windows")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fig13(change: dict[str, dict[str, list[float]]], path: Path, snr: float = 20.0) -> None:
    """The rebuilt Fig. 13 (``study.fig13_change``): one panel per scour case."""
    sensors = list(next(iter(change.values())))
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharey=False)
    for ax, (name, per) in zip(axes.flat, change.items(), strict=True):
        w = 0.2
        for k, s in enumerate(sensors):
            v = np.abs(np.nan_to_num(np.array(per[s]), nan=0.0))
            ax.bar(np.arange(6) + (k - 1.5) * w, v, w, label=s)
        ax.set_xticks(range(6), FIG13_MODES)
        ax.set_title(name)
        ax.set_ylabel("|frequency change|, %")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Fig. 13 rebuilt: change of M1–M6 at S1–S4 (60 km/h, road A, SNR {snr:g}, pencil)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _why(o: Outcome) -> str:
    z = ", ".join(f"{m} z={v:+.1f}" for m, v in o.z_scores.items())
    sh = ", ".join(f"{m} {v:+.3f} %" for m, v in o.shifts_percent.items())
    return (
        f"truth {o.job.location} {dict(zip(SUPPORTS, o.job.depths_m, strict=True))}, located {o.location} "
        f"{o.supports}; {o.job.speed_kmh:g} km/h, road {o.job.road_class}, SNR {o.job.snr:g}; "
        f"shifts {sh}; {z}"
        + (f"; error {o.error}" if o.error else "")
        + (f"; {o.undecided}" if o.undecided else "")
    )


def write_report(
    out: Path,
    config: StudyConfig,
    results: list[JobResult],
    outcomes: list[Outcome],
    wall_s: float,
    runner: str,
    with_fig13: bool = True,
    other_tables: dict[int, dict[str, dict[str, float]]] | None = None,
) -> dict[str, Any]:
    """report.md with its plots and results.json; every number is computed in ``study``;
    ``other_tables``: other seeds' scatter tables, for the method comparisons over seeds."""
    out.mkdir(parents=True, exist_ok=True)
    summ = summary(outcomes)
    table = scatter_table(results)
    judged = verdicts(summ, table, config.truth, other_tables, config.seed)
    summ["departure_error_s"] = departure_spread(results)
    confusion = plot_confusion(outcomes, out / "confusion.png")
    plot_detection(summ, out / "detection.png")
    plot_depth(outcomes, out / "depth.png")
    plot_scatter(results, out / "scatter.png")
    change = fig13_change() if with_fig13 else {}
    if change:
        plot_fig13(change, out / "fig13.png")
    met = all(v.met for v in judged if v.met is not None)
    failed = [v for v in judged if v.met is False and not v.undecided]
    verdict = "yes" if met else ("no" if failed else "not decided: too few passes for some targets")
    lines = [
        *_header_lines(config, results, outcomes, wall_s, runner),
        *_target_lines(judged),
        *_location_lines(summ, confusion, outcomes, config.location_log10_odds),
        *_field_lines(config, summ, outcomes),
        *_identification_lines(table),
        *_fig13_lines(change),
        *_run_lines(results),
        f"- all targets met: {verdict}",
    ]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    payload = {
        "config": dict(config.__dict__),
        "summary": summ,
        "scatter_percent": table,
        "fig13_change_percent": change,
        "wall_s": wall_s,
        "runner": runner,
        "all_targets_met": met,
        "outcomes": [_outcome_json(o) for o in outcomes],
    }
    (out / "results.json").write_text(json.dumps(payload, indent=1, default=float))
    return payload


def _header_lines(
    config: StudyConfig, results: list[JobResult], outcomes: list[Outcome], wall_s: float, runner: str
) -> list[str]:
    return [
        "# scourwatch study report",
        "",
        f"{len(outcomes)} randomised test passes after {config.baseline_passes} healthy baseline passes "
        f"(seed {config.seed}; speed {config.speed_kmh[0]:g}–{config.speed_kmh[1]:g} km/h, road "
        f"{'/'.join(config.roads)}, SNR {config.snr[0]:g}–{config.snr[1]:g}, "
        f"truck mass ×{config.mass_factor[0]:g}–{config.mass_factor[1]:g}, "
        f"locations {', '.join(config.locations)}, depths "
        f"{', '.join(f'{d:g}' for d in config.depths_m)} m). Runner: {runner}; wall time {wall_s:.0f} s "
        f"({wall_s / max(1, len(results)):.2f} s per pass). "
        f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        (
            f"Truth: **random** — {config.bridges} bridges drawn (soil ×{config.soil_factor[0]:g}–"
            f"{config.soil_factor[1]:g}, deck and substructure E ×{config.E_factor[0]:g}–"
            f"{config.E_factor[1]:g}, "
            f"mass ×{config.bridge_mass_factor[0]:g}–{config.bridge_mass_factor[1]:g}, either soil profile), "
            f"{config.baseline_passes} baseline passes each; the locator knows only the design model; "
            f"half the scoured depths continuous U({config.continuous_depths_m[0]:g}, "
            f"{config.continuous_depths_m[1]:g}) m."
            if config.truth == "random"
            else "Truth: **design** — every pass on the design model itself (depths on the 0.5 m grid)."
        ),
        "",
        f"Code: {CODE_AT_START}.",
        "",
        config.seeds_line or f"Seed {config.seed} (not checked against the seed ledger).",
        "",
        "Method: each pass runs the graph's cores (VBI → seeded noise at the pass's SNR → departure detector "
        "→ stabilised matrix pencil); the alarm is a one-sided Student-t test per mode at a "
        f"{100 * config.false_alarm_rate:g} % target false-alarm rate (Šidák over M1, M4, M5, M6); "
        "location and depth come from inverting the FE model's shift-versus-depth map.",
        "",
    ]


CODE_AT_START = code_version()
"""The code a study ran on: taken when the command started (this module is imported first), not
when the report is written — the tree may change under a long run (a report once said 'with
local changes' of files its passes never imported)."""


def _target_lines(judged: list[Verdict]) -> list[str]:
    lines = ["## Targets", "", "| target | wanted | measured | met |", "|---|---|---|---|"]
    for v in judged:
        met = "–" if v.met is None else ("yes" if v.met else (v.undecided or "**no**"))
        lines.append(f"| {v.target} | {v.wanted} | {v.measured} | {met} |")
    return lines


def _location_lines(
    summ: dict[str, Any], confusion: np.ndarray, outcomes: list[Outcome], log10_odds: float
) -> list[str]:
    lines = [
        "",
        "## Location per depth and location",
        "",
        "![detection](detection.png)",
        "",
        "Depth rows hold passes whose scoured supports share one depth (single supports and the paper's "
        "case-D kind); several supports at different depths are counted apart above.",
        "",
        "| depth | " + " | ".join(LOCATIONS[1:]) + " |",
        "|---|" + "---|" * (len(LOCATIONS) - 1),
    ]
    for d, per in summ["located"].items():
        cells = [f"{per[loc]['located']}/{per[loc]['n']}" if loc in per else "–" for loc in LOCATIONS[1:]]
        lines.append(f"| {d} m | " + " | ".join(cells) + " |")
    lines += [
        "",
        "![confusion](confusion.png)",
        "",
        "Confusion matrix (rows: truth; columns: located):",
        "",
        "| truth \\ located | " + " | ".join([*LOCATIONS, "undetermined", "error"]) + " |",
        "|---|" + "---|" * (len(LOCATIONS) + 2),
    ]
    for i, loc in enumerate(LOCATIONS):
        lines.append(f"| {loc} | " + " | ".join(str(v) for v in confusion[i]) + " |")
    missed = [o for o in outcomes if not o.correct]
    wrong = [o for o in outcomes if o.alerted and o.names_unscoured]
    n_alerts = sum(o.alerted for o in outcomes)
    lines += [
        "",
        "## Alerts that name an unscoured support",
        "",
        f"{len(wrong)} of {n_alerts} alerts named a support that was not scoured (the worst failure:"
        " an inspector sent to the wrong support); a set is named only at odds of at least"
        f" {10**log10_odds:.3g} to 1 against its best rival, else the alert says the location is"
        " undetermined between the candidates.",
        "",
    ]
    lines += [f"- {_why(o)}; runner-up {o.runner_up}, log10 odds {o.log10_odds:.2f}" for o in wrong]
    lines += ["", "## Where it went wrong", ""]
    if missed:
        lines += [f"- {_why(o)}" for o in missed]
    else:
        lines.append("Every test pass was located correctly (healthy passes: no alarm).")
    return [*lines, "", "## Depth", "", "![depth](depth.png)", ""]


def _field_lines(config: StudyConfig, summ: dict[str, Any], outcomes: list[Outcome]) -> list[str]:
    """The field-realism tables: bridges and their fitted factors, continuous depths, unclipped
    depth error per soil profile, 0.5 m at the pier without M6, departure errors."""
    lines = ["", "## The field is not the model", ""]
    bridges: dict[int, Outcome] = {}
    for o in outcomes:
        bridges.setdefault(o.job.bridge, o)
    lines += [
        "Each study bridge (truth, drawn) and the factors the locator's model update fitted to its "
        f"{config.baseline_passes}-pass baseline:",
        "",
        "| bridge | soil (fit) | deck E (fit) | substructure E (fit) | mass (fit) | soil profile |",
        "|---|---|---|---|---|---|",
    ]
    names = ("soil_stiffness_factor", "deck_E_factor", "substructure_E_factor", "mass_factor")
    for b, o in sorted(bridges.items()):
        cells = [
            f"{o.job.truth[k]:.3f} ({o.fitted[n]:.3f})" if n in o.fitted else f"{o.job.truth[k]:.3f} (–)"
            for k, n in enumerate(names)
        ]
        lines.append(f"| {b} | " + " | ".join(cells) + f" | {o.job.truth[4]} |")
    cont = summ.get("located_continuous", {})
    if cont:
        lines += ["", "Continuous depths (one support), located:", "", "| depth | located |", "|---|---|"]
        for k, v in cont.items():
            lines.append(f"| {k} | {100 * v['rate']:.1f} % ({v['located']}/{v['n']}) |")
    lines += [
        "",
        "Depth error of the located supports, estimate − truth, unclipped:",
        "",
        "| soil profile | supports | RMSE | bias | median abs | 90th pct abs | within ±0.25 m | within ±1σ |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, st in summ["depth_error"].items():
        if st["n"]:
            lines.append(
                f"| {k} | {st['n']} | {st['rmse_m']:.3f} m | {st['bias_m']:+.3f} m "
                f"| {st['median_abs_m']:.3f} m | {st['p90_abs_m']:.3f} m "
                f"| {100 * st['within_0.25m']:.1f} % | {100 * st['coverage_1sigma']:.1f} % |"
            )
    p5 = summ["pier_0.5m_with_and_without_M6"]
    if p5["n"]:
        lines += [
            "",
            f"0.5 m at the pier: located {p5['with_M6']}/{p5['n']} with M6, {p5['without_M6']}/{p5['n']} "
            "with M6 withheld (what M6 itself carries).",
        ]
    dep = summ.get("departure_error_s", {})
    if dep.get("n"):
        lines += [
            "",
            f"Departure detection: {100 * dep['found_share']:.1f} % of sensor windows; detected − true "
            f"departure over {dep['n']} windows: median {dep['median_s']:+.3f} s, 5–95 % "
            f"{dep['p5_s']:+.3f}…{dep['p95_s']:+.3f} s, 1–99 % {dep['p1_s']:+.3f}…{dep['p99_s']:+.3f} s, "
            f"range {dep['min_s']:+.3f}…{dep['max_s']:+.3f} s.",
        ]
    return lines


def _identification_lines(table: dict[str, dict[str, float]]) -> list[str]:
    lines = [
        "## Identification: frequency scatter on the same healthy windows",
        "",
        "Over the healthy test passes, % of each mode's frequency in the simulated signal (the pencil on a "
        "noise-free pass: the integrator's period elongation included). `pencil`: this project's default; "
        "`ssi`: pyoma2 SSI-cov on the very window and decimation the pencil sees, same model orders; "
        "`fft`: largest peak of the 32 s spectrum, parabolic (sub-bin) interpolation; `fft plain`: the "
        "paper's peak picking, the largest bin. Scatter is the standard deviation; RMS error also counts "
        "bias (a plain FFT peak lands on the same bin every time, so it scatters little yet errs up to "
        "half a bin).",
        "",
        "| mode@sensor | pencil σ | SSI σ | FFT σ | plain FFT σ | pencil RMSE | SSI RMSE | FFT RMSE | "
        "plain FFT RMSE | plain FFT / pencil (RMSE) | SSI / pencil (RMSE) | n |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, row in table.items():
        p_, s_, f_, q_ = (row.get(m, math.nan) for m in ("pencil", "ssi", "fft", "fft_plain"))
        pe, se, fe, qe = (row.get(f"{m}_rmse", math.nan) for m in ("pencil", "ssi", "fft", "fft_plain"))
        lines.append(
            f"| {key} | {p_:.4f} | {s_:.4f} | {f_:.4f} | {q_:.4f} | {pe:.4f} | {se:.4f} | {fe:.4f} | "
            f"{qe:.4f} | {qe / pe:.1f}× | {se / pe:.2f}× | {row['pencil_n']} |"
        )
    return [*lines, "", "![scatter](scatter.png)", ""]


def _fig13_lines(change: dict[str, dict[str, list[float]]]) -> list[str]:
    if not change:
        return []
    lines = [
        "## Fig. 13 rebuilt from simulated signals",
        "",
        "![fig13](fig13.png)",
        "",
        "| case | sensor | " + " | ".join(FIG13_MODES) + " |",
        "|---|---|" + "---|" * 6,
    ]
    for name, per in change.items():
        for s, v in per.items():
            cells = " | ".join("–" if not math.isfinite(x) else f"{x:+.2f}" for x in v)
            lines.append(f"| {name} | {s} | {cells} |")
    return lines


def _run_lines(results: list[JobResult]) -> list[str]:
    fails = [r for r in results if r.error]
    lines = ["", "## Runs", "", f"- passes run: {len(results)}, failed: {len(fails)}"]
    lines += [f"  - pass {r.job.index}: {r.error}" for r in fails]
    dep = [e for r in results for e in r.departure_error_s.values()]
    if dep:
        lines.append(
            f"- departure detection delay: {min(dep):+.3f} … {max(dep):+.3f} s "
            f"(median {np.median(dep):+.3f} s)"
        )
    return lines


def _outcome_json(o: Outcome) -> dict[str, Any]:
    return {
        "index": o.job.index,
        "truth": o.job.location,
        "depths_m": o.job.depths_m,
        "continuous": o.job.continuous,
        "bridge": o.job.bridge,
        "located": o.location,
        "supports": o.supports,
        "depth_estimate_m": o.depths_m,
        "depth_sigma_m": o.depth_sigma_m,
        "depth_sigma_parts_m": o.depth_sigma_parts_m,
        "confidence": o.confidence,
        "runner_up": o.runner_up,
        "log10_odds": None if not math.isfinite(o.log10_odds) else o.log10_odds,
        "candidates": o.candidates,
        "names_unscoured": o.names_unscoured,
        "z": o.z_scores,
        "shifts_percent": o.shifts_percent,
        "speed_kmh": o.job.speed_kmh,
        "road": o.job.road_class,
        "snr": o.job.snr,
        "mass_factor": o.job.mass_factor,
        "error": o.error,
        "undecided": o.undecided,
    }


# -- the accelerometer sweep (issue 13) -----------------------------------------------------------
def plot_sweep(points: list[dict[str, Any]], path: Path) -> None:
    """Located % per depth, false alarms and departures found against noise density (log x)."""
    plt = _plt()
    d = [p["noise_density_ug"] for p in points]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    depths = sorted({k for p in points for k in p["located_per_depth"]}, key=float)
    for depth in depths:
        ax.plot(d, [100 * p["located_per_depth"].get(depth, {}).get("rate", np.nan) for p in points],
                "o-", label=f"{depth} m located")  # fmt: skip
    fa = [100 * p["false_alarms"] / max(1, p["healthy_passes"]) for p in points]
    ax.plot(d, fa, "k^--", label="false alarms (healthy passes)")
    ax.set_ylabel("%")
    ax.set_title("Location (windows from the configured departures)", fontsize=9)
    for source, style in (("accelerometers", "s-"), ("axle", "d--")):
        bx.plot(d, [100 * p["departures"][source]["within_share"] for p in points], style,
                label=f"{source}: found within ±{points[0]['departures']['tolerance_s']:g} s")  # fmt: skip
    bx.set_title("Departures found per pass", fontsize=9)
    for a in (ax, bx):
        a.set_xscale("log")
        a.set_xlabel("noise density on every channel, µg/√Hz")
        a.set_ylim(-3, 103)
        a.axhline(95, color="grey", lw=0.8, ls=":")
        a.legend(fontsize=7, loc="lower left")
        for x, name in ((0.3, "force-balance"), (22.5, "ADXL355"), (100, "low-cost MEMS")):
            a.axvline(x, color="tab:grey", lw=0.5, alpha=0.5)
            a.text(x * 1.08, 50, name, fontsize=6, rotation=90, va="center", color="tab:grey")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_sweep_report(
    out: Path, config: StudyConfig, points: list[SweepPoint], wall_s: float, runner: str
) -> dict[str, Any]:
    """report.md (a table per density and the plot) and results.json of a noise-density sweep."""
    out.mkdir(parents=True, exist_ok=True)
    summ = [p.summary() for p in points]
    plot_sweep(summ, out / "sweep.png")
    n_test = len(points[0].outcomes) if points else 0
    depths = sorted({k for p in summ for k in p["located_per_depth"]}, key=float)
    lines = [
        "# scourwatch accelerometer sweep",
        "",
        f"The same {n_test} randomised test passes after {config.baseline_passes} healthy baseline passes "
        f"(seed {config.seed}; speed {config.speed_kmh[0]:g}–{config.speed_kmh[1]:g} km/h, road "
        f"{'/'.join(config.roads)}, truck mass ×{config.mass_factor[0]:g}–{config.mass_factor[1]:g}, truth "
        f"{config.truth}{f', {config.bridges} bridges' if config.truth == 'random' else ''}) at each noise "
        "density, white, on all four channels (sensor_nodes.physics); each density learns its own baseline. "
        f"Windows start at the {'axle detector’s' if config.departures == 'axle' else 'sensors’'} "
        "departures; "
        f"the departure columns give both sources on every pass (axle detector jitter "
        f"{1e3 * config.axle_jitter_s:g} ms). Runner: {runner}; wall time {wall_s:.0f} s. "
        f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        f"Code: {CODE_AT_START}.",
        "",
        config.seeds_line or f"Seed {config.seed} (not checked against the seed ledger).",
        "",
        "![sweep](sweep.png)",
        "",
        "## Location and false alarms against noise density",
        "",
        "| µg/√Hz | " + " | ".join(f"{d} m located" for d in depths) + " | continuous | false alarms |",
        "|---|" + "---|" * (len(depths) + 2),
    ]
    for p in summ:
        cells = []
        for d in depths:
            c = p["located_per_depth"].get(d)
            cells.append(f"{100 * c['rate']:.1f} % (n={c['n']})" if c and c["n"] else "–")
        cont = p["located_continuous"].get("all")
        cells.append(f"{100 * cont['rate']:.1f} % (n={cont['n']})" if cont else "–")
        cells.append(f"{p['false_alarms']}/{p['healthy_passes']}")
        lines.append(f"| {p['noise_density_ug']:g} | " + " | ".join(cells) + " |")
    tol = summ[0]["departures"]["tolerance_s"] if summ else 0.3
    lines += [
        "",
        f"## Departures against noise density (found within ±{tol:g} s of the truth, per pass)",
        "",
        "| µg/√Hz | accelerometers (median of the sensors) | median error | p95 abs error | axle detector | "
        "S1 | S2 | S3 | S4 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for p in summ:
        a, x = p["departures"]["accelerometers"], p["departures"]["axle"]
        per = [
            f"{100 * p['departures']['per_sensor'][s]['within_share']:.0f} %"
            for s in ("S1", "S2", "S3", "S4")
        ]
        lines.append(
            f"| {p['noise_density_ug']:g} | "
            f"{100 * a['within_share']:.1f} % ({a['within_tolerance']}/{a['n']}) | "
            f"{a['median_s']:+.3f} s | {a['p95_abs_s']:.3f} s | {100 * x['within_share']:.1f} % "
            f"({x['within_tolerance']}/{x['n']}) | " + " | ".join(per) + " |"
        )
    lines += [
        "",
        "Accelerometers: the departure each sensor dates from its own signal (sensor_nodes.departure), "
        "fused as the locator does (the median of those within 1 s of the latest). Axle detector: strips at "
        "the deck ends "
        "count axles in and out (sensor_nodes.axle); its departure is the last exit leaving the deck empty.",
    ]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    payload = {"config": dict(config.__dict__), "points": summ, "wall_s": wall_s, "runner": runner}
    (out / "results.json").write_text(json.dumps(payload, indent=1, default=float))
    return payload
