"""Typed records of what crosses the graph, beside their messages: one ``Alert`` for the message,
the log line and ``--alerts-json``, so its fields are spelt in one place.

Pure Python: a record converts to and from its message by attribute, so no rclpy import is needed
here (the message class is passed in, or read from the message itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from bridge_model.names import ALERT_LOCATIONS, SUPPORT_TITLES

LOCATION_CODE: dict[str, int] = {name: code for code, name in enumerate(ALERT_LOCATIONS)}
"""Alert location name → ScourAlert.location code (the constants LOCATION_* of the message)."""
SUPPORT_CODE = len(ALERT_LOCATIONS)
"""ScourAlert.LOCATION_SUPPORT: one support of a bridge file's, not the paper's (its name in supports)."""


def location_code(location: str) -> int:
    """The ScourAlert.location code of a location name (a bridge file's support: LOCATION_SUPPORT)."""
    return LOCATION_CODE.get(location, SUPPORT_CODE)


ALERT_JSON_KEYS: tuple[str, ...] = (
    "pass",
    "location",
    "supports",
    "depths_m",
    "depth_sigma_m",
    "shifts_percent",
    "sensors_used",
    "confidence",
    "runner_up",
    "runner_up_log10_odds",
    "candidates",
    "undetermined",
    "stamp",
)
"""The keys of one alert in ``scourwatch run --alerts-json`` (README)."""


def location_of(supports: list[str], candidates: list[list[str]] | None = None) -> str:
    """'none', the one support, 'several', or 'undetermined' (candidates, none of them named)."""
    if not supports:
        return "undetermined" if candidates else "none"
    return supports[0] if len(supports) == 1 else "several"


def set_name(supports: list[str] | tuple[str, ...]) -> str:
    """A support set as one string: "pier", "lhs+pier" (ScourAlert.candidates, runner-ups)."""
    return "+".join(supports)


def set_title(supports: list[str] | tuple[str, ...], titles: dict[str, str] | None = None) -> str:
    """A support set as a person reads it: "LHS abutment + pier" (``titles``: another bridge's)."""
    names = SUPPORT_TITLES if titles is None else titles
    return " + ".join(names.get(s, s) for s in supports) or "no support"


def odds_text(log10_odds: float) -> str:
    """Odds to one, as read: "∞", "3.2", "1.2e+04", "1e+1734" (beyond a float's range)."""
    if math.isinf(log10_odds):
        return "∞"
    return f"{10.0**log10_odds:.3g}" if log10_odds < 100 else f"1e+{log10_odds:.0f}"


@dataclass(frozen=True)
class Alert:
    """Where the locator believes the bridge is losing foundation support (scour_msgs/ScourAlert)."""

    pass_id: int
    supports: list[str]
    """Every support found scoured, left to right."""
    depths_m: dict[str, float]
    """Scour depth per support, m below the pile head."""
    depth_sigma_m: dict[str, float]
    shifts_percent: dict[str, float]
    """Decision modes' shifts from the baseline, % (M1, M4, M5, M6)."""
    sensors_used: list[str] = field(default_factory=list)
    confidence: float = 0.0
    """Posterior probability of these supports against the best other set."""
    stamp: float = 0.0
    """End of the window that raised it, s (sim time)."""
    window_start_s: float = math.nan
    window_end_s: float = math.nan
    windows_per_hour: dict[str, float] = field(default_factory=dict)
    """A traffic stream's usable windows per hour so far, per mode (empty for passes)."""
    runner_up: list[str] = field(default_factory=list)
    """The best support set in which a named support is not scoured ([]: none)."""
    runner_up_log10_odds: float = math.inf
    """log10 of the odds of ``supports`` (or the best candidate) against ``runner_up``."""
    candidates: list[list[str]] = field(default_factory=list)
    """Location undetermined: the support sets the alert is between, best first (``supports`` empty)."""
    undetermined: str = ""
    """Why the location is undetermined ('' when located)."""

    @property
    def location(self) -> str:
        return location_of(self.supports, self.candidates)

    def to_json(self) -> dict[str, Any]:
        out = {
            "pass": self.pass_id,
            "location": self.location,
            "supports": list(self.supports),
            "depths_m": dict(self.depths_m),
            "depth_sigma_m": dict(self.depth_sigma_m),
            "shifts_percent": dict(self.shifts_percent),
            "sensors_used": list(self.sensors_used),
            "confidence": self.confidence,
            "runner_up": list(self.runner_up),
            "runner_up_log10_odds": None
            if math.isinf(self.runner_up_log10_odds)
            else self.runner_up_log10_odds,
            "candidates": [list(c) for c in self.candidates],
            "undetermined": self.undetermined,
            "stamp": self.stamp,
        }
        assert tuple(out) == ALERT_JSON_KEYS
        if self.windows_per_hour:  # a stream's alert says how often its windows come
            out["windows_per_hour"] = dict(self.windows_per_hour)
        return out

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Alert:
        return cls(
            pass_id=int(d["pass"]),
            supports=list(d["supports"]),
            depths_m=dict(d["depths_m"]),
            depth_sigma_m=dict(d["depth_sigma_m"]),
            shifts_percent=dict(d["shifts_percent"]),
            sensors_used=list(d.get("sensors_used", [])),
            confidence=float(d.get("confidence", 0.0)),
            stamp=float(d.get("stamp", 0.0)),
            windows_per_hour={str(k): float(v) for k, v in (d.get("windows_per_hour") or {}).items()},
            runner_up=list(d.get("runner_up") or []),
            runner_up_log10_odds=(
                math.inf if d.get("runner_up_log10_odds") is None else float(d["runner_up_log10_odds"])
            ),
            candidates=[list(c) for c in d.get("candidates") or []],
            undetermined=str(d.get("undetermined", "")),
        )

    def text(self) -> str:
        """The one-line form printed by ``scourwatch run`` and logged by the locator."""
        shifts = ", ".join(f"{m} {v:+.2f} %" for m, v in self.shifts_percent.items() if not math.isnan(v))
        where = {**SUPPORT_TITLES, "several": "several supports"}
        depths = ", ".join(
            f"{s} {self.depths_m[s]:.2f} ± {self.depth_sigma_m.get(s, math.nan):.2f} m"
            for s in self.supports
            if s in self.depths_m
        )
        unit = "window" if self.windows_per_hour else "pass"
        if self.location == "undetermined" and len(self.candidates) == 1:  # locator_node.confirm
            named = set_title(self.candidates[0])
            return f"ALERT {unit} {self.pass_id}: scour, location not confirmed ({named}?) — {shifts}"
        if self.location == "undetermined":
            between = " or ".join(set_title(c) for c in self.candidates)
            return f"ALERT {unit} {self.pass_id}: scour, location undetermined between {between} — {shifts}"
        rival = (
            f"; runner-up {set_title(self.runner_up)} at odds {odds_text(self.runner_up_log10_odds)} to 1"
            if self.runner_up
            else ""
        )
        return (
            f"ALERT {unit} {self.pass_id}: scour at {where.get(self.location, self.location)} "
            f"({depths or ', '.join(self.supports)}) — {shifts}; confidence {self.confidence:.2f}{rival}"
        )

    def to_msg(self, msg_type: Any, stamp: Any) -> Any:
        """A ``scour_msgs/ScourAlert`` (``msg_type``) with header stamp ``stamp`` (a builtin Time)."""
        msg = msg_type()
        msg.header.stamp = stamp
        msg.pass_id = self.pass_id
        msg.location = location_code(self.location)
        msg.supports = list(self.supports)
        msg.modes = list(self.shifts_percent)
        msg.shifts_percent = [float(v) for v in self.shifts_percent.values()]
        msg.sensors_used = list(self.sensors_used)
        msg.confidence = float(self.confidence)
        msg.depths_m = [float(self.depths_m[s]) for s in self.supports]
        msg.depth_sigma_m = [float(self.depth_sigma_m[s]) for s in self.supports]
        msg.window_start_s, msg.window_end_s = float(self.window_start_s), float(self.window_end_s)
        msg.window_modes = list(self.windows_per_hour)
        msg.windows_per_hour = [float(v) for v in self.windows_per_hour.values()]
        msg.runner_up = list(self.runner_up)
        msg.runner_up_log10_odds = float(self.runner_up_log10_odds)
        msg.candidates = [set_name(c) for c in self.candidates]
        msg.undetermined = self.undetermined
        return msg

    @classmethod
    def from_msg(cls, msg: Any) -> Alert:
        supports = list(msg.supports)
        stamp = float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)
        return cls(
            pass_id=int(msg.pass_id),
            supports=supports,
            depths_m=dict(zip(supports, (float(d) for d in msg.depths_m), strict=False)),
            depth_sigma_m=dict(zip(supports, (float(d) for d in msg.depth_sigma_m), strict=False)),
            shifts_percent={m: float(v) for m, v in zip(msg.modes, msg.shifts_percent, strict=False)},
            sensors_used=list(msg.sensors_used),
            confidence=float(msg.confidence),
            stamp=stamp,
            window_start_s=float(msg.window_start_s),
            window_end_s=float(msg.window_end_s),
            windows_per_hour={
                str(m): float(v)
                for m, v in zip(
                    getattr(msg, "window_modes", []), getattr(msg, "windows_per_hour", []), strict=False
                )
            },
            runner_up=list(getattr(msg, "runner_up", [])),
            runner_up_log10_odds=float(getattr(msg, "runner_up_log10_odds", math.inf)),
            candidates=[[s for s in str(c).split("+") if s] for c in getattr(msg, "candidates", [])],
            undetermined=str(getattr(msg, "undetermined", "")),
        )


@dataclass(frozen=True)
class Episode:
    """One loud episode of one sensor's continuous signal (``sensor_nodes.impulses``), in samples
    of its stream and in units of its noise σ: what the locator fuses into deck events."""

    start_index: int
    end_index: int
    """The last loud sample."""
    date_index: int
    """The end of the tail's ring-down (what a departure is dated at)."""
    head_peak: float
    """Largest |x|/σ within the head (where an entry shows)."""
    tail_peak: float
    """Largest |x|/σ within the tail (where an exit shows)."""


def episodes_of(msg: Any) -> list[Episode]:
    """The episodes of a ``scour_msgs/Episodes`` message (its parallel arrays, one per field)."""
    fields = (msg.start_index, msg.end_index, msg.date_index, msg.head_peak, msg.tail_peak)
    return [
        Episode(int(a), int(b), int(c), float(h), float(t)) for a, b, c, h, t in zip(*fields, strict=False)
    ]


def modes_msg(
    msg_type: Any,
    estimate_type: Any,
    pass_id: int,
    window_s: tuple[float, float],
    stamp: Any,
    ok: bool,
    reason: str,
    estimates: list[dict[str, Any]],
) -> Any:
    """A ``scour_msgs/ModalEstimates`` (``msg_type``) of the window ``window_s`` (start, end; sim
    time, s) stamped ``stamp`` (a builtin Time: its end), each estimate a ``ModalEstimate``
    (``estimate_type``) filled from a dict of its fields (sensor_id, mode, frequency_hz, …)."""
    msg = msg_type()
    msg.header.stamp = stamp
    msg.pass_id = pass_id
    msg.window_start_s, msg.window_end_s = window_s
    msg.window_ok, msg.reason = ok, reason
    for fields in estimates:
        e = estimate_type()
        for k, v in fields.items():
            setattr(e, k, v)
        msg.estimates.append(e)
    return msg
