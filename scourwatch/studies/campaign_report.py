"""A campaign's report.md and plots: the site's weather, control charts, frequency–temperature
scatter and the compensation models compared (every number comes from ``campaign.results_json``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from locator_node.baseline import Baseline
from locator_node.compensate import LAGS_H, MODELS
from locator_node.locate import PLAN
from scourwatch.studies.campaign import TEST_PLAN_KEYS
from scourwatch.studies.provenance import code_version

CHART_KEYS = ("S2/M1", "S1/M4", "S3/M5", "S4/M6")


def window_series(run: dict[str, Any]) -> dict[str, Any]:
    """Per window, what the plots need (also saved as windows.json, so a report can be redrawn)."""
    fits = run["fits"].get("hinge-lag", {}).get("hinge_lag", {})
    lag = fits.get("S2/M1", {}).get("lag_h", 0.0)
    i_lag = LAGS_H.index(lag) if lag in LAGS_H else 0
    keys = [Baseline.key(m.sensor, m.mode) for m in PLAN]
    freq: dict[str, list[float | None]] = {k: [] for k in TEST_PLAN_KEYS}
    for o in run["outcomes"]:
        for k in TEST_PLAN_KEYS:
            e = o.estimates[keys.index(k)]
            freq[k].append(float(e.frequency_hz) if e is not None and e.valid else None)
    weather = run["weather"]
    t = np.array(run["times"])
    z = {
        model: {
            mode: [r.get("z", {}).get(mode) if not r.get("learning") else None for r in rows]
            for mode in ("M1", "M4", "M5", "M6")
        }
        for model, rows in run["decisions"].items()
    }
    return {
        "t_days": t.tolist(),
        "air_c": [c.air_c for c in run["conditions"]],
        "deck_lagged_c": [c.deck_lagged_c[i_lag] for c in run["conditions"]],
        "lag_h": lag,
        "frost_index_cday": [c.frost_index_cday for c in run["conditions"]],
        "core_c": weather.at(t, "core_c").tolist(),
        "frost_bottom_m": [float(weather.frozen(x).bottom_m) for x in t],
        "frequency_hz": freq,
        "z": z,
        "threshold_z": [r.get("threshold_z") for r in run["decisions"][run["config"].compensation]],
        "alarm": {m: [bool(r.get("alarm_persisted")) for r in rows] for m, rows in run["decisions"].items()},
        "suspended": [
            "suspended" in r.get("undecided", "") for r in run["decisions"][run["config"].compensation]
        ],
        "learning": [bool(r.get("learning")) for r in run["decisions"][run["config"].compensation]],
    }


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_weather(run: dict[str, Any], path: Path) -> None:
    """The site model's parts: annual cycle, weather anomaly, daily cycle (a week), and the frost."""
    plt = _plt()
    w = run["weather"]
    run_hours = w.hours >= 0
    days = w.hours[run_hours] / 24.0
    air, annual, deck = w.air_c[run_hours], w.annual_c[run_hours], w.deck_c[run_hours]
    anomaly, daily, core = w.anomaly_c[run_hours], w.daily_c[run_hours], w.core_c[run_hours]
    fig, ax = plt.subplots(4, 1, figsize=(10, 9), sharex=False)
    ax[0].plot(days, air, lw=0.3, color="0.6", label="air")
    ax[0].plot(days, annual, lw=1.5, label="annual cycle")
    ax[0].plot(days, deck, lw=0.4, label="deck surface (lagged)")
    ax[0].set_ylabel("°C")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[0].set_title(f"{w.site.name}: air temperature and its parts (seed {run['config'].seed})")
    ax[1].plot(days, anomaly, lw=0.8, color="tab:purple")
    ax[1].set_ylabel("weather anomaly, °C")
    week = days <= 7
    ax[2].plot(days[week] * 24, daily[week], label="daily cycle")
    ax[2].plot(days[week] * 24, (deck - annual - anomaly)[week], label="deck − annual − anomaly")
    ax[2].plot(days[week] * 24, (core - annual - anomaly)[week], label="core − annual − anomaly")
    ax[2].set_xlabel("hour of the first week")
    ax[2].set_ylabel("°C")
    ax[2].legend(fontsize=8)
    d = np.arange(w.frost_bottom_m.size)
    ax[3].fill_between(d, -w.frost_top_m, -w.frost_bottom_m, color="tab:blue", alpha=0.5, step="post")
    ax[3].set_ylabel("frozen layer, m below ground")
    ax[3].set_xlabel("campaign day")
    for a in ax[:2]:
        a.set_xlabel("campaign day")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_control(series: dict[str, Any], res: dict[str, Any], path: Path) -> None:
    """Frequency and residual z against time, with temperature and the alarms (default model)."""
    plt = _plt()
    t = np.array(series["t_days"])
    model = res["compensation"]
    fig, axes = plt.subplots(len(CHART_KEYS), 2, figsize=(14, 2.6 * len(CHART_KEYS)), sharex=True)
    ev = res["event"]
    for row, key in enumerate(CHART_KEYS):
        mode = key.split("/")[1]
        f = np.array([np.nan if v is None else v for v in series["frequency_hz"][key]])
        a = axes[row, 0]
        a.plot(t, f, ".", ms=2, color="tab:blue")
        a.set_ylabel(f"{key} Hz")
        b = a.twinx()
        b.plot(t, series["deck_lagged_c"], lw=0.5, color="tab:red", alpha=0.6)
        b.set_ylabel("deck °C (lagged)", color="tab:red", fontsize=8)
        z = np.array([np.nan if v is None else v for v in series["z"][model][mode]])
        c = axes[row, 1]
        sus = np.array(series["suspended"])
        c.plot(t[~sus], z[~sus], ".", ms=2, color="tab:green", label="residual z")
        c.plot(t[sus], z[sus], ".", ms=2, color="0.7", label="suspended (frost)")
        thr = np.array([np.nan if v is None else v for v in series["threshold_z"]])
        if mode == "M1":
            c.plot(t, -thr, lw=0.8, color="k", label="alarm threshold")
            al = np.array(series["alarm"][model])
            c.plot(t[al], z[al], "x", color="tab:red", ms=4, label="alarm")
        c.set_ylabel(f"{mode} z ({model})")
        c.set_ylim(-25, 15)
        if row == 0:
            c.legend(fontsize=7, loc="lower left")
        for x in (a, c):
            if ev:
                x.axvline(ev["start_day"], color="tab:orange", lw=1)
                if ev.get("day_reaches_0_5m") is not None:
                    x.axvline(ev["day_reaches_0_5m"], color="tab:orange", lw=1, ls="--")
            x.axvspan(0, res["train_days"], color="0.9", zorder=-1)
    for a in axes[-1]:
        a.set_xlabel("campaign day (grey: training)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_scatter(series: dict[str, Any], path: Path) -> None:
    plt = _plt()
    T = np.array(series["deck_lagged_c"])
    frost = np.array(series["frost_index_cday"]) > 0
    fig, axes = plt.subplots(1, len(CHART_KEYS), figsize=(15, 3.6))
    for a, key in zip(axes, CHART_KEYS, strict=True):
        f = np.array([np.nan if v is None else v for v in series["frequency_hz"][key]])
        a.plot(T[~frost], f[~frost], ".", ms=2, label="unfrozen")
        a.plot(T[frost], f[frost], ".", ms=2, color="tab:cyan", label="frost index > 0")
        a.set_xlabel(f"deck °C, lag {series['lag_h']:g} h")
        a.set_ylabel(f"{key} Hz")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_models(series: dict[str, Any], res: dict[str, Any], path: Path) -> None:
    plt = _plt()
    t = np.array(series["t_days"])
    fig, axes = plt.subplots(len(MODELS), 1, figsize=(12, 2.4 * len(MODELS)), sharex=True)
    for a, model in zip(axes, MODELS, strict=True):
        z = np.array([np.nan if v is None else v for v in series["z"][model]["M1"]])
        al = np.array(series["alarm"][model])
        a.plot(t, z, ".", ms=2)
        a.plot(t[al], z[al], "x", color="tab:red", ms=4)
        m = res["models"][model]
        a.set_title(
            f"{model}: M1 residual z; {m['alarm_windows_before_event']} alarm windows before any scour",
            fontsize=9,
        )
        a.set_ylim(-40, 20)
    axes[-1].set_xlabel("campaign day")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(out: Path, run: dict[str, Any], res: dict[str, Any], argv: list[str] | None = None) -> None:
    series = window_series(run)
    (out / "windows.json").write_text(json.dumps(series))
    plot_weather(run, out / "weather.png")
    plot_control(series, res, out / "control.png")
    plot_scatter(series, out / "scatter.png")
    plot_models(series, res, out / "models.png")
    ev = res["event"]
    lines = [
        f"# Campaign: {res['days']} days on the {res['site']} site",
        "",
        f"Generated by `scourwatch campaign {' '.join(argv or [])}` from the code at {code_version()};"
        f" seed {res['seed']}; {res['windows_used']} windows used ({res['windows_failed']} failed),"
        f" {res['windows_per_day']} a day from day-of-year {res['start_day_of_year']:g};"
        f" training {res['train_days']:g} days ({res['training_windows']} windows);"
        f" accelerometers {res['noise_density_ug']:g} µg/√Hz; alarm rate {res['false_alarm_rate']:g}"
        f" per window, persist {res['persist']}; {res['timing_s']['total']:.0f} s"
        f" ({res['seconds_per_day']:.2f} s per simulated day).",
        "",
        "## Numbers",
        "",
        f"- compensation (default): **{res['compensation']}**",
        f"- false alarms (alerts before any scour): **{res['false_alarms']}**",
        f"- event: {json.dumps(ev) if ev else 'none'}",
        f"- detection delay (days from reaching the depth to the first alert naming the support):"
        f" {json.dumps(res['detection_delay_days'])}",
        f"- depth at the first alert naming the support: {json.dumps(res['depth_at_first_alert'])}",
        f"- world frequency range over the healthy period (max − min, % of median):"
        f" {json.dumps(res['frequency_range_percent'])}",
        f"- identified range (0.5–99.5 percentiles): {json.dumps(res['identified_range_percent'])}",
        "",
        "## Compensation models compared (the same windows)",
        "",
        "| model | alarm windows before scour | alarm days | alerts before scour"
        " | alarm delay from 0.5 m, d | windows suspended |",
        "|---|---|---|---|---|---|",
    ]
    for model, m in res["models"].items():
        delay = m["alarm_delay_days_0_5m"]
        lines.append(
            f"| {model} | {m['alarm_windows_before_event']} | {m['alarm_days_before_event']} |"
            f" {m['false_alarms'] if m['located'] else '–'} | {'–' if delay is None else f'{delay:.2f}'} |"
            f" {m['windows_suspended']} |"
        )
    fit = res["fits"].get(res["compensation"], {})
    lines += [
        "",
        "`none` is the plain baseline (the training windows' mean and scatter); `hinge-lag` is linear"
        " in the lagged deck temperature with a freezing hinge where the training saw the cold; `pca`"
        " projects out the principal components of the training frequencies. While the locator's frost"
        " index is above 0 (and 2 days after), the alarm is suspended (grey in the control chart).",
        "",
        "## Fit (training period)",
        "",
        "| mode | lags h | coefficients | residual scale Hz | dof |",
        "|---|---|---|---|---|",
    ]
    for key, h in sorted(fit.get("hinge_lag", {}).items()):
        coef = ", ".join(f"{c:.5g}" for c in h["coefficients"])
        lags = " + ".join(f"{x:g}" for x in h.get("lags_h", [h["lag_h"]]))
        lines.append(f"| {key} | {lags} | {coef} | {h['scale_hz']:.3g} | {h['dof']} |")
    lines += [
        "",
        "## Plots",
        "",
        "![weather](weather.png)",
        "",
        "Control charts (left: frequency and the lagged deck temperature; right: the residual z of the"
        " default model, alarms marked; orange: scour starts / reaches 0.5 m):",
        "",
        "![control](control.png)",
        "",
        "![scatter](scatter.png)",
        "",
        "![models](models.png)",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
