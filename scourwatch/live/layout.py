"""The Foxglove layout of a bridge's live view, generated from the locator's plan for that bridge:
M1 and each support's local mode against the baseline, M1 per sensor, the alert log, the latest
block and the live spectrum of every sensor, diagnostics and the locator's reasons.

``docs/foxglove_layout.json`` is this for the paper's bridge (``python -m tools.docs`` writes it;
a test fails if it drifts); ``scourwatch layout --bridge FILE`` writes it for any bridge and
``scourwatch run --foxglove`` leaves the run's own in its log directory.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from bridge_model.fem.bridge import layout_of
from locator_node.bridge_plan import BridgePlan

SPECTRUM_TOPIC = "/foxglove/spectrum/{sensor}"
"""Each sensor's amplitude spectrum, served by ``scour-foxglove`` (Foxglove has no spectrum panel)."""


def _path(value: str, label: str) -> dict[str, Any]:
    return {"value": value, "enabled": True, "timestampMethod": "receiveTime", "label": label}


def _estimate(mode: str, sensor: str | None, field: str) -> str:
    """A message path into /scour/modes' estimates (by sensor only where the mode has several)."""
    where = f'{{mode=="{mode}"}}' + (f'{{sensor_id=="{sensor}"}}' if sensor else "")
    return f"/scour/modes.estimates[:]{where}.{field}"


def _shifts(plan: BridgePlan) -> dict[str, Any]:
    """M1 at its sharpest sensor and every watched support's local mode, shift from the baseline."""
    m1 = next(t.sensor for t in plan.tracked if t.mode == "M1")
    local = [t for t in plan.tracked if t.support is not None]
    at = {t.mode: [u.sensor for u in plan.tracked if u.mode == t.mode] for t in local}
    paths = [_path(_estimate("M1", m1, "shift_percent"), f"M1@{m1}")]
    paths += [
        _path(
            _estimate(t.mode, t.sensor if len(at[t.mode]) > 1 else None, "shift_percent"),
            f"{t.mode}@{t.sensor}",
        )
        for t in local
    ]
    title = f"M1 at {m1}; " + ", ".join(f"{t.mode} {t.sensor}" for t in local)
    return {
        "title": f"Frequency shift from the baseline, % ({title})",
        "paths": paths,
        "showLegend": True,
        "legendDisplay": "floating",
        "xAxisVal": "timestamp",
        "showXAxisLabels": True,
        "showYAxisLabels": True,
    }


def _per_sensor(sensors: list[str], tracking_m1: list[str]) -> dict[str, dict[str, Any]]:
    """M1 at each sensor that tracks it, each sensor's latest block and its live spectrum."""
    return {
        "Plot!m1": {
            "title": "M1 frequency per sensor, Hz",
            "paths": [_path(_estimate("M1", s, "frequency_hz"), s) for s in tracking_m1],
            "showLegend": True,
            "xAxisVal": "timestamp",
        },
        "RawMessages!alerts": {"topicPath": "/scour/alerts", "diffEnabled": False, "expansion": "all"},
        "RawMessages!reason": {"topicPath": "/scour/modes.reason", "diffEnabled": False},
        "Plot!signals": {
            "title": "Latest block per sensor, m/s² (noisy, /bridge/sensor/Sx)",
            "paths": [_path(f"/bridge/sensor/{s}.accel", s) for s in sensors],
            "showLegend": True,
            "xAxisVal": "index",
        },
        "Plot!spectra": {
            "title": "Amplitude spectrum of the last 8 s per sensor (bridge-computed), m/s²",
            "paths": [_path(SPECTRUM_TOPIC.format(sensor=s) + ".amplitude", s) for s in sensors],
            "showLegend": True,
            "xAxisVal": "custom",
            "xAxisPath": {
                "value": SPECTRUM_TOPIC.format(sensor=sensors[0]) + ".frequency_hz",
                "enabled": True,
            },
        },
    }


ARRANGEMENT: dict[str, Any] = {
    "direction": "column",
    "first": {
        "direction": "row",
        "first": "Plot!shifts",
        "second": {
            "direction": "column",
            "first": "Plot!m1",
            "second": "RawMessages!alerts",
            "splitPercentage": 55,
        },
        "splitPercentage": 55,
    },
    "second": {
        "direction": "row",
        "first": "Plot!signals",
        "second": {
            "direction": "row",
            "first": "Plot!spectra",
            "second": {
                "direction": "column",
                "first": "DiagnosticSummary!diag",
                "second": "RawMessages!reason",
            },
            "splitPercentage": 65,
        },
        "splitPercentage": 40,
    },
    "splitPercentage": 55,
}
"""Where the panels sit: shifts beside M1 and the alerts above; blocks, spectra, diagnostics below."""


def foxglove_layout(plan: BridgePlan) -> dict[str, Any]:
    """The layout (Foxglove's *Import layout* JSON) of ``plan``'s bridge."""
    sensors = [s.name for s in layout_of(plan.config).sensors]
    m1 = {t.sensor for t in plan.tracked if t.mode == "M1"}
    per_sensor = _per_sensor(sensors, [s for s in sensors if s in m1])
    diagnostics = {
        "topicToRender": "/diagnostics",
        "pinnedIds": [],
        "hardwareIdFilter": "",
        "sortByLevel": True,
    }
    return {
        "configById": {"Plot!shifts": _shifts(plan), **per_sensor, "DiagnosticSummary!diag": diagnostics},
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": ARRANGEMENT,
    }


def plan_of(bridge_file: str | Path | None) -> BridgePlan:
    """The locator's plan of a bridge file (None: the paper's); ValueError for a bridge without
    sensors, the bridge file's own error for a bad file."""
    from bridge_model.bridge_file import PAPER_FILE, load_bridge
    from locator_node.bridge_plan import plan_for

    return plan_for(load_bridge(bridge_file or PAPER_FILE))


def layout_text(plan: BridgePlan) -> str:
    """The layout as the file Foxglove imports (indented, UTF-8, a final newline)."""
    return json.dumps(foxglove_layout(plan), indent=2, ensure_ascii=False) + "\n"


def write_layout(plan: BridgePlan, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(layout_text(plan), encoding="utf-8")
    return path
