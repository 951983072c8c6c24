"""A campaign's results: its alerts, the first alert of each scour event (right or wrong, with its
signed delay), and the JSON summary a report is made from."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from locator_node.baseline import Baseline
from locator_node.locate import PLAN
from scourwatch.studies.campaign import TEST_PLAN_KEYS, CampaignConfig, ScourEvent


def alerts_of(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every alert: a support set named, or scour with its location undetermined (candidates)."""
    return [
        {
            "day": round(r["t"], 4),
            "supports": r["supports"],
            "candidates": r.get("candidates", []),
            "depths_m": r["depths_m"],
        }
        for r in rows
        if r.get("supports") or r.get("candidates")
    ]


def first_alert(alerts: list[dict[str, Any]], support: str, start_day: float) -> dict[str, Any] | None:
    """How the event was first told, judged on its first alert after the scour began: the day the
    first alert named the scoured support, unless an alert before it named a support that was not
    scoured (then the event is told wrongly, whatever came later). Undetermined alerts name none."""
    after = [a for a in alerts if a["day"] >= start_day]
    wrong = [a for a in after if set(a["supports"]) - {support}]
    named = [a for a in after if support in a["supports"] and not set(a["supports"]) - {support}]
    if not after:
        return None
    first_named = named[0] if named else None
    first_wrong = wrong[0] if wrong else None
    told_wrongly = first_wrong is not None and (
        first_named is None or first_wrong["day"] < first_named["day"]
    )
    return {
        "first_alert_day": after[0]["day"],
        "first_alert": after[0],
        "named": first_named,
        "told_wrongly": told_wrongly,
        "first_wrong": first_wrong,
        "alerts_after_start": len(after),
        "alerts_naming_unscoured": len(wrong),
        "undetermined_before_named": sum(
            1 for a in after if not a["supports"] and (first_named is None or a["day"] < first_named["day"])
        ),
    }


def model_results(config: CampaignConfig, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One temperature model's decisions over the campaign: its alerts, false alarms, the first
    alert of the event (right or wrong), signed delays, windows suspended and decided."""
    ev = config.event
    alerts = alerts_of(rows)
    start = ev.start_day if ev else math.inf
    false = [a for a in alerts if a["day"] < start]
    told = first_alert(alerts, ev.support, ev.start_day) if ev is not None else None
    first = None
    if ev is not None and told is not None and told["named"] is not None and not told["told_wrongly"]:
        first = told["named"]
    alarms = [r["t"] for r in rows if r.get("alarm_persisted")]
    false_alarm_windows = [t for t in alarms if t < start]
    timing = _event_timing(config, rows, alarms, first)
    decided = [r for r in rows if not r.get("learning") and not r.get("error") and r.get("z")]
    return {
        "first_unsuspended_window_after_0_5m": timing["first_unsuspended_window_after_0_5m"],
        "detection_delay_from_thaw_days": timing["detection_delay_from_thaw_days"],
        "false_alarms": len(false),
        "false_alarm_days": sorted({math.floor(a["day"]) for a in false}),
        "alarm_windows_before_event": len(false_alarm_windows),
        "alarm_days_before_event": len({math.floor(t) for t in false_alarm_windows}),
        "alarm_delay_days_0_5m": timing["alarm_delay_days_0_5m"],
        "alerts": alerts,
        "detection_delay_days": timing["detection_delay_days"],
        "depth_at_first_alert": _depth_at_first(ev, alerts, first) if ev is not None and first else None,
        "told": told,
        "windows_suspended": sum(1 for r in rows if "suspended" in r.get("undecided", "")),
        "windows_decided": len(decided),
    }


def _depth_at_first(ev: ScourEvent, alerts: list[dict[str, Any]], first: dict[str, Any]) -> dict[str, Any]:
    return {
        "day": first["day"],
        "alerted_m": first["depths_m"].get(ev.support),
        "true_m": round(ev.depth_at(first["day"]), 4),
        "wrong_support_alerts_before": sum(
            1 for a in alerts if ev.start_day <= a["day"] < first["day"] and a["supports"]
        ),
    }


def _event_timing(
    config: CampaignConfig, rows: list[dict[str, Any]], alarms: list[float], first: dict[str, Any] | None
) -> dict[str, Any]:
    """When the owner knew: signed delays of the first right alert after the scour reached 0.5 m
    and 1 m (negative: it came before the scour was that deep), of the first persisted alarm, and
    from the first window the frost no longer suspended (the thaw)."""
    ev = config.event
    delay: dict[str, float | None] = {"0.5m": None, "1m": None}
    if ev is not None:
        for label, d in (("0.5m", 0.5), ("1m", 1.0)):
            reach = ev.day_reaches(d)
            if reach is not None and first is not None:
                delay[label] = round(first["day"] - reach, 4)
    alarm_delay, unsuspended, from_thaw = None, None, None
    reach = ev.day_reaches(0.5) if ev else None
    if ev is not None and reach is not None:
        after = [t for t in alarms if t >= ev.start_day]
        alarm_delay = round(after[0] - reach, 4) if after else None
        after_reach = [
            r["t"]
            for r in rows
            if r["t"] >= reach and r.get("z") and "suspended" not in r.get("undecided", "")
        ]
        unsuspended = after_reach[0] if after_reach else None
    if first is not None and unsuspended is not None and reach is not None and unsuspended > reach + 0.5:
        from_thaw = round(first["day"] - unsuspended, 4)
    return {
        "first_unsuspended_window_after_0_5m": unsuspended,
        "detection_delay_from_thaw_days": from_thaw,
        "alarm_delay_days_0_5m": alarm_delay,
        "detection_delay_days": delay,
    }


def healthy_ranges(run: dict[str, Any]) -> tuple[dict[str, float], dict[str, float]]:
    """Before the event: each mode's true frequency range and each tracked mode's identified range
    (0.5–99.5 %), % of its median: how far the seasons move what the locator sees."""
    ev = run["config"].event
    healthy_end = ev.start_day if ev else math.inf
    healthy = [(t, o) for t, o in zip(run["times"], run["outcomes"], strict=True) if t < healthy_end]
    freq_range = {}
    for mode in ("M1", "M2", "M3", "M4", "M5", "M6"):
        v = np.array([o.true_hz[mode] for _, o in healthy if o.true_hz and mode in o.true_hz])
        if v.size:
            freq_range[mode] = round(float(100 * (v.max() - v.min()) / np.median(v)), 3)
    ident_range = {}
    for key in TEST_PLAN_KEYS:
        i = next(k for k, m in enumerate(PLAN) if Baseline.key(m.sensor, m.mode) == key)
        found = [o.estimates[i] for _, o in healthy]
        v = np.array([e.frequency_hz for e in found if e is not None and e.valid])
        if v.size > 10:
            lo, hi = np.percentile(v, [0.5, 99.5])
            ident_range[key] = round(float(100 * (hi - lo) / np.median(v)), 3)
    return freq_range, ident_range


def results_json(run: dict[str, Any]) -> dict[str, Any]:
    """A campaign run as its JSON summary: the configuration, the default model's figures at the
    top, every model's under ``models``, the seasons' ranges, fits and timing."""
    config: CampaignConfig = run["config"]
    ev = config.event
    per_model = {model: model_results(config, rows) for model, rows in run["decisions"].items()}
    for model, res in per_model.items():
        per_model[model] = {"located": model == config.compensation, **res}
    default = per_model[config.compensation]
    freq_range, ident_range = healthy_ranges(run)
    event = None
    if ev is not None:
        event = {"support": ev.support, "depth_m": ev.depth_m, "start_day": ev.start_day,
                 "ramp_days": ev.ramp_days, "day_reaches_0_5m": ev.day_reaches(0.5),
                 "day_reaches_1m": ev.day_reaches(1.0)}  # fmt: skip
    top = ("false_alarms", "alerts", "detection_delay_days", "detection_delay_from_thaw_days",
           "first_unsuspended_window_after_0_5m", "depth_at_first_alert", "told")  # fmt: skip
    return {
        "site": config.site.name,
        "days": config.days,
        "start_day_of_year": config.start_day_of_year,
        "windows_per_day": config.windows_per_day,
        "seed": config.seed,
        "train_days": config.train_days,
        "training_windows": run["n_train"],
        "windows_used": sum(1 for o in run["outcomes"] if not o.error),
        "windows_failed": sum(1 for o in run["outcomes"] if o.error),
        "compensation": config.compensation,
        **{k: default[k] for k in top[:2]},
        "event": event,
        **{k: default[k] for k in top[2:]},
        "frequency_range_percent": freq_range,
        "identified_range_percent": ident_range,
        "models": per_model,
        "fits": run["fits"],
        "noise_density_ug": config.noise_density_ug,
        "false_alarm_rate": config.false_alarm_rate,
        "persist": config.persist,
        "timing_s": run["timing_s"],
        "seconds_per_day": run["timing_s"]["total"] / config.days,
    }


def save(run: dict[str, Any], out: Path) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    res = results_json(run)
    (out / "results.json").write_text(json.dumps(res, indent=1, default=float))
    return res
