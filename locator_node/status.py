"""What the locator says about itself: its /diagnostics values, the alert a decision makes, the
log line of a decision and of a trained compensation. Pure (no ROS): plain dicts and strings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from locator_node.compensate import Compensation, ReadingPairs
from locator_node.identify import ModalEstimate
from locator_node.liveness import Liveness
from locator_node.locate import Locator, WindowResult
from locator_node.stream import StreamWindows
from msgs_schema.records import Alert

__all__ = [
    "Tally",
    "alert_of",
    "baseline_values",
    "compensation_values",
    "decision_line",
    "estimate_fields",
    "fit_text",
    "learnt_report",
    "level_and_message",
    "model_values",
    "save_baseline",
    "sensor_values",
    "stream_rates",
    "stream_values",
    "window_reasons",
]


@dataclass
class Tally:
    """The locator's running counts and last words, as its /diagnostics shows them."""

    windows: int = 0
    with_problems: int = 0
    undecided: int = 0
    """Windows that could not be decided, or whose alarm no scour state explained."""
    alerts: int = 0
    last_problem: str = ""
    last_window: str = ""
    notes: list[str] = field(default_factory=list)
    """The last 20 notes (repairs, sensors offline and back, ...)."""

    def note(self, text: str) -> None:
        self.notes = [*self.notes[-19:], text]

    def decided(self, label: str, ok: bool, sensors: str, problems: list[str], undecided: bool) -> None:
        """A decided window (``label``: "pass 5"; ``sensors``: those whose windows were used)."""
        self.windows += 1
        self.last_window = f"{label}: " + ("ok" if ok else f"used {sensors}; " + "; ".join(problems))
        if not ok:
            self.last_problem = self.last_window
            self.with_problems += 1
        self.undecided += undecided

    def flagged(self, label: str, reason: str, quiet: bool) -> None:
        """A window not used (``quiet``: an expected one, not the last problem)."""
        if not quiet:
            self.last_problem = f"{label}: {reason}"
        self.windows += 1
        self.with_problems += 1
        self.last_window = self.last_problem

    def values(self) -> dict[str, Any]:
        return {
            "windows": self.windows,
            "windows_with_problems": self.with_problems,
            "windows_undecided": self.undecided,
            "alerts": self.alerts,
        }


def alert_of(
    result: WindowResult, pass_id: int, t_start: float, t_end: float, rates: dict[str, float]
) -> Alert:
    """The alert of an alerting decision on the window [t_start, t_end] (sim time, s)."""
    return Alert(
        pass_id=pass_id,
        supports=list(result.supports),
        depths_m=dict(result.depths_m),
        depth_sigma_m=dict(result.depth_sigma_m),
        shifts_percent=dict(result.shifts_percent),
        sensors_used=list(result.sensors_used),
        confidence=result.confidence,
        stamp=t_end,
        window_start_s=t_start,
        window_end_s=t_end,
        windows_per_hour={m: round(r, 1) for m, r in rates.items()},
        runner_up=list(result.runner_up),
        runner_up_log10_odds=result.log10_odds,
        candidates=[list(c) for c in result.candidates],
        undetermined=result.undetermined,
    )


def estimate_fields(e: ModalEstimate) -> dict[str, Any]:
    """A decided window's estimate of one tracked mode, as ``scour_msgs/ModalEstimate`` fields."""
    names = ("frequency_hz", "damping_ratio", "quality", "shift_percent", "valid", "sigma_hz", "z")
    return {"sensor_id": e.sensor, "mode": e.mode, **{k: getattr(e, k) for k in names}}


def window_reasons(result: WindowResult, problems: list[str]) -> tuple[list[str], list[str]]:
    """A decided window's reasons on /scour/modes (its problems, learning, undecided, a mode set
    aside), and those of them worth a note in the log."""
    reasons = [*problems, *(["learning baseline"] if result.learning and not problems else [])]
    notes = []
    if result.undecided:
        reasons.append(result.undecided)
        notes.append(result.undecided)
    if result.set_aside:
        reasons.append(f"{result.set_aside} set aside: no scour state explains it with the other modes")
        notes.append(reasons[-1])
    return reasons, notes


def decision_line(
    result: WindowResult, locator: Locator, unit: str, pass_id: int, start: int, sensors: str, reason: str
) -> str:
    """The log line of a decision that raised no alert: its state, window and modes found."""
    state = "no scour"
    if result.learning or result.undecided:
        state = "learning baseline" if result.learning else "not decided"
    elif result.alarm and locator.alarm_run < locator.config.persist:
        state = f"alarm {locator.alarm_run} of {locator.config.persist} in a row, no alert yet"
    found = sum(1 for e in result.estimates if e.valid)
    detail = f"window from sample {start} at {sensors}; {found}/{len(result.estimates)} modes found"
    return f"{unit} {pass_id}: {state} ({detail}{'; ' + reason if reason else ''})"


def compensation_values(locator: Locator, readings: ReadingPairs) -> dict[str, Any]:
    """The compensation on /diagnostics: its training period, fit and residual scatter per mode."""
    comp = locator.compensation
    if comp is None:
        return {"compensation": "none"}
    th = readings.thermometers
    out: dict[str, Any] = {
        "compensation": comp.model if comp.fitted else f"{comp.model} (training)",
        "compensation_training_windows": len(comp.rows),
        "compensation_skipped_frost": comp.skipped_frost,
        "thermometer_readings": readings.received,
        "thermometer_late_readings": readings.late,
        "air_c": f"{th.air_c:.2f}" if th.last_time_days is not None else "none",
        "frost_index_cday": f"{th.frost_index_cday:.1f}",
    }
    if comp.fitted:
        summary = comp.summary()
        out["compensation_training_days"] = ",".join(f"{d:.3f}" for d in summary["training_days"])
        for key, h in summary["hinge_lag"].items():
            out[f"compensation_{key}_lags_h"] = ",".join(f"{x:g}" for x in h["lags_h"])
            out[f"compensation_{key}_hinge"] = str(h["hinge"]).lower()
            out[f"compensation_{key}_scatter_hz"] = f"{h['scale_hz']:.3e}"
        pca = summary["pca"]
        if pca is not None:
            out["compensation_pca_explained"] = ",".join(f"{x:.3f}" for x in pca["explained"])
            for mode, scale in zip(pca["modes"], pca["scale_hz"], strict=True):
                out[f"compensation_pca_{mode}_scatter_hz"] = f"{scale:.3e}"
    return out


def stream_rates(sw: StreamWindows | None, online: list[str]) -> dict[str, float]:
    """Used windows per hour of stream so far, per mode (a stream only)."""
    if sw is None:
        return {}
    told = sw.told_s(online) or 0.0
    return sw.per_hour(told)


def stream_values(sw: StreamWindows | None, online: list[str]) -> dict[str, Any]:
    """A stream's windows on /diagnostics: how far the episodes are told, used and cut per mode."""
    if sw is None:
        return {}
    told = sw.told_s(online)
    out: dict[str, Any] = {"stream_told_s": f"{told:.3f}" if told is not None else "none"}
    for m, rate in stream_rates(sw, online).items():
        out[f"windows_per_hour_{m}"] = f"{rate:.1f}"
        out[f"windows_used_{m}"] = sw.used[m]
        out[f"windows_cut_{m}"] = sw.cut[m]
    return out


def baseline_values(locator: Locator) -> dict[str, Any]:
    return {
        "baseline": "learning" if locator.learning() else "ready",
        "baseline_windows": locator.windows_learnt,
    }


def model_values(locator: Locator) -> dict[str, Any]:
    """The updated model on /diagnostics: factors, their σ, residual per mode."""
    u = locator.update
    if u is None:
        return {"model": "design" if not locator.learning() else "learning"}
    out: dict[str, Any] = {"model": "updated to the baseline"}
    for k, v in u.factors.items():
        out[f"model_{k}"] = f"{v:.4f}"
        out[f"model_{k}_sigma"] = f"{u.sigma.get(k, math.nan):.4f}"
    for m, r in u.residual_percent.items():
        out[f"model_residual_{m}_percent"] = f"{r:+.3f}"
    return out


def learnt_report(locator: Locator, save_path: str = "") -> list[tuple[str, str]]:
    """What a completed baseline learnt, in order, each ("note" | "info", text): windows screened
    out, the model update, the trained compensation (kept in the baseline from here), and its
    saving to ``save_path`` (if any)."""
    out = [
        ("note", f"baseline: {key}: {len(dropped)} window(s) dropped, > 5 % from the median")
        for key, dropped in locator.screened.items()
    ]
    out.append((
        "info",
        f"model updated to the baseline: {locator.update.summary()}"
        if locator.update is not None
        else "baseline learnt; no model update (the design model is used)",
    ))  # fmt: skip
    comp = locator.compensation
    if comp is not None:
        locator.baseline.compensation = comp.to_json()
        out.append(("info", f"compensation ({comp.model}) trained: {fit_text(comp)}"))
    if save_path:
        saved, trouble = save_baseline(locator, save_path)
        out.append(("info", saved) if saved else ("note", trouble))
    return out


def save_baseline(locator: Locator, path: str) -> tuple[str, str]:
    """Save a learnt baseline: (the log line, "") or ("", the trouble). One that cannot be saved
    is said, and the learnt one is used all the same: the window that completed it is still
    decided (it once failed as "decision failed")."""
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        locator.baseline.save(path)
    except OSError as exc:
        return "", f"baseline learnt but not saved to {path}: {exc}"
    return f"baseline learnt and saved to {path}", ""


def sensor_values(
    s: str, blocks: int, blocks_per_s: float, liveness: Liveness, now: float, last_departure: dict[str, str]
) -> dict[str, Any]:
    """One sensor on the locator's /diagnostics: blocks, their rate, silence, last departure."""
    silent = now - liveness.last_wall[s] if s in liveness.last_wall else math.inf
    return {
        f"{s}_blocks": blocks,
        f"{s}_blocks_per_s": f"{blocks_per_s:.1f}",
        f"{s}_silent_s": f"{silent:.1f}" if math.isfinite(silent) else "never",
        f"{s}_last_departure": last_departure.get(s, "none"),
    }


def level_and_message(gone: list[str], last_problem: str, notes: list[str]) -> tuple[int, str]:
    """The status level (0 ok, 1 warn) and message: sensors gone first, else the last problem,
    else the last note."""
    level = 1 if (last_problem or gone or notes) else 0
    if gone:
        return level, f"offline: {', '.join(gone)}"
    return level, last_problem or (notes[-1] if notes else "ok")


def fit_text(comp: Compensation) -> str:
    """One line for the log: training period and each mode's scatter and lags."""
    s = comp.summary()
    days = s["training_days"]
    period = f"days {days[0]:.2f}–{days[1]:.2f}" if days else "no days"
    fits = "; ".join(
        f"{k} lags {'+'.join(f'{x:g}' for x in h['lags_h'])} h{' hinge' if h['hinge'] else ''}"
        f" scatter {h['scale_hz']:.2e} Hz"
        for k, h in s["hinge_lag"].items()
        if k.endswith(("/M1", "/M4", "/M5", "/M6"))
    )
    return f"{s['training_windows']} windows, {period} ({s['skipped_frost']} skipped: frost); {fits}"
