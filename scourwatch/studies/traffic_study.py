"""Arrivals, departures and usable windows read from a stream's own signals (``scourwatch
traffic``, ``make study-traffic`` → docs/traffic/report.md).

* Detection: one long mixed stream (default 2 h at 300 vehicles/h, ≈ 600 vehicles) through the
  stream kernel, read by four sensors at each noise density: the share of departures that left the
  deck empty found within 0.3 s (per vehicle type of the last to leave), the dating error, and the
  used windows that a vehicle entered (must be none) or that began with one still on the deck.
* Windows against traffic volume: half an hour at each of 30–600 vehicles/h: usable windows per
  hour per mode (M1 16 s, local modes 1.5 s), at the first density.

Every stream and every sensor's noise is seeded; the report's seeds are checked against the seed
ledger (``provenance``), the tuning seed (7) chose the detector's constants.
"""

from __future__ import annotations

import functools
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from locator_node.occupancy import WINDOW_S, deck_events, score, windows
from scour_sim_node.config import SimulationConfig
from scour_sim_node.road import generate_profile
from scour_sim_node.stream import Stream
from scour_sim_node.traffic import TrafficConfig, vehicles
from scourwatch.studies.provenance import code_version
from sensor_nodes.impulses import ImpulseTracker
from sensor_nodes.physics import SensorNoise, SensorSpec

SENSORS = ("S1", "S2", "S3", "S4")
ENTRY_SENSOR, EXIT_SENSOR = "S1", "S3"
"""The sensors at the deck's entry-end (LHS) and exit-end (RHS) abutments."""
TUNING_SEED = 7


def simulate(rate_per_h: float, duration_s: float, seed: int) -> tuple[Stream, np.ndarray]:
    traffic = TrafficConfig(duration_s=duration_s, vehicles_per_hour=(rate_per_h,), seed=seed)
    sim = SimulationConfig(approach_m=20.0)
    road = generate_profile(traffic.road_class, -60.0, 200.0, np.random.default_rng([seed, 8]))
    stream = Stream(vehicles(traffic), duration_s, road, sim=sim)
    accel = np.concatenate([b.accel for b in stream.blocks(1 << 16)])
    return stream, accel


def read(accel: np.ndarray, density_ug: float, seed: int, rate_hz: float) -> dict[str, Any]:
    """Every sensor's episodes at one noise density (the sensors' own seeded noise)."""
    spec = SensorSpec(noise_density_ug=density_ug, sample_rate_hz=rate_hz)
    episodes = {}
    for k, name in enumerate(SENSORS):
        noisy = accel[:, k] + SensorNoise(spec, seed=seed * 10 + k).draw(accel.shape[0])
        tracker = ImpulseTracker(rate_hz)
        found = []
        for i in range(0, noisy.size, 250):
            found += tracker.feed(noisy[i : i + 250], i)
        episodes[name] = found
    return episodes


def evaluate(stream: Stream, accel: np.ndarray, density_ug: float, seed: int) -> dict[str, Any]:
    rate_hz = 1.0 / stream.sim.dt
    duration = (accel.shape[0] - 1) / rate_hz
    events = deck_events(read(accel, density_ug, seed, rate_hz), rate_hz, ENTRY_SENSOR, EXIT_SENSOR)
    wins = windows(events, duration)
    truth = stream.truth()
    spans = [(float(t["enters_s"]), float(t["leaves_s"])) for t in truth]
    sc = score(events, wins, spans)
    # Found per type of the vehicle whose exit emptied the deck.
    last_type: dict[str, list[bool]] = {}
    for i, hit in sc.emptied_by:
        last_type.setdefault(str(truth[i]["vehicle"]), []).append(hit)
    hours = duration / 3600.0
    errors = np.array(sc.errors_s)
    return {
        "density_ug": density_ug,
        "vehicles": len(truth),
        "empty_departures": sc.empty_departures,
        "found_within_0_3s": sc.found,
        "found_share": sc.found / sc.empty_departures if sc.empty_departures else None,
        "found_by_type": {k: [int(sum(v)), len(v)] for k, v in sorted(last_type.items())},
        "error_median_s": float(np.median(errors)) if errors.size else None,
        "error_p95_abs_s": float(np.percentile(np.abs(errors), 95)) if errors.size else None,
        "windows_used": sc.windows_used,
        "windows_per_hour": {m: sc.windows_used.get(m, 0) / hours for m in WINDOW_S},
        "windows_entered": sc.windows_entered,
        "windows_loaded": sc.windows_loaded,
        "events": len(events),
    }


def plot_windows(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    rates = [r["vehicles_per_hour"] for r in rows]
    for mode in WINDOW_S:
        ax.plot(
            rates, [r["windows_per_hour"][mode] for r in rows], "o-", label=f"{mode} ({WINDOW_S[mode]:g} s)"
        )
    ax.set_xlabel("traffic, vehicles per hour")
    ax.set_ylabel("usable windows per hour")
    ax.set_title("Free-vibration windows found in the stream's own signals")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass(frozen=True)
class TrafficStudy:
    """What ``scourwatch traffic`` runs: one long stream per noise density, then a sweep of
    traffic rates (one shorter stream each, seeds ``seed + 1 + k``)."""

    seed: int = 2026
    duration_s: float = 7200.0
    vehicles_per_hour: float = 300.0
    densities: tuple[float, ...] = (1.0, 10.0)
    """µg/√Hz; the sweep uses the first."""
    sweep: tuple[float, ...] = (30.0, 60.0, 120.0, 300.0, 600.0)
    sweep_duration_s: float = 1800.0


def run_traffic_study(study: TrafficStudy, out: Path, seeds_line: str = "") -> dict[str, Any]:
    """The study, its ``summary.json``, ``report.md`` and ``windows.png`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    say = functools.partial(print, file=sys.stderr, flush=True)
    say(f"stream: {study.duration_s:g} s at {study.vehicles_per_hour:g} vehicles/h …")
    stream, accel = simulate(study.vehicles_per_hour, study.duration_s, study.seed)
    detection = [evaluate(stream, accel, d, study.seed) for d in study.densities]
    del accel
    sweep = []
    for k, rate in enumerate(study.sweep):
        say(f"sweep {k + 1}/{len(study.sweep)}: {rate:g} vehicles/h …")
        s, a = simulate(rate, study.sweep_duration_s, study.seed + 1 + k)
        row = evaluate(s, a, study.densities[0], study.seed + 1 + k)
        row["vehicles_per_hour"] = rate
        sweep.append(row)
    if sweep:
        plot_windows(sweep, out / "windows.png")
    summary = {
        "code": code_version(),
        "seed": study.seed,
        "tuning_seed": TUNING_SEED,
        "detection": detection,
        "sweep": sweep,
        "wall_s": time.perf_counter() - t0,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "report.md").write_text(report_text(study, summary, seeds_line))
    return summary


def report_text(study: TrafficStudy, summary: dict[str, Any], seeds_line: str = "") -> str:
    lines = [
        "# Traffic streams: departures, arrivals and windows from the signals",
        "",
        "Generated by `make study-traffic` (`scourwatch traffic`) from the code at"
        f" {summary['code']}; stream seed {study.seed} (the detector's constants were chosen on seed"
        f" {TUNING_SEED}); {summary['wall_s']:.0f} s.",
        "",
        seeds_line or "Seeds: not checked against the seed ledger.",
        "",
        f"## Detection: {study.duration_s / 3600:g} h at {study.vehicles_per_hour:g} vehicles/h"
        " (80 % cars, 10 % truck2, 10 % truck5; 40–90 km/h; road A)",
        "",
        "| µg/√Hz | vehicles | departures leaving the deck empty | found within 0.3 s"
        " | by the last vehicle's type | dating error median / p95 | used windows M1 / local"
        " | entered by a vehicle | began loaded |",
        "|---|---|---|---|---|---|---|---|---|",
        *map(_detection_row, summary["detection"]),
    ]
    if summary["sweep"]:
        lines += _sweep_lines(study, summary["sweep"])
    lines += [
        "",
        "Found: a detected departure (an event whose exit-end sensor rang hardest at its end) dated within"
        " 0.3 s of the truth. Entered: a used window into which a vehicle came (must be 0). Began loaded:"
        " a used window that began with a vehicle still on the deck (a car that came on while a heavy"
        " vehicle kept the deck loud).",
        "",
    ]
    return "\n".join(lines)


def _detection_row(r: dict[str, Any]) -> str:
    share = f"{100 * r['found_share']:.1f} %" if r["found_share"] is not None else "–"
    by = ", ".join(f"{k} {a}/{n}" for k, (a, n) in r["found_by_type"].items())
    err = "–"
    if r["error_median_s"] is not None:
        err = f"{r['error_median_s']:+.3f} / {r['error_p95_abs_s']:.3f} s"
    w = r["windows_used"]
    return (
        f"| {r['density_ug']:g} | {r['vehicles']} | {r['empty_departures']} |"
        f" **{share}** ({r['found_within_0_3s']})"
        f" | {by} | {err} | {w.get('M1', 0)} / {w.get('M4', 0)} | **{r['windows_entered']}** |"
        f" {r['windows_loaded']} |"
    )


def _sweep_lines(study: TrafficStudy, sweep: list[dict[str, Any]]) -> list[str]:
    lines = [
        "",
        f"## Usable windows per hour against traffic ({study.sweep_duration_s / 60:g} min each,"
        f" {study.densities[0]:g} µg/√Hz)",
        "",
        "![windows](windows.png)",
        "",
        "| vehicles/h | vehicles | "
        + " | ".join(f"{m} ({WINDOW_S[m]:g} s)" for m in WINDOW_S)
        + " | entered |",
        "|---|---|" + "---|" * len(WINDOW_S) + "---|",
    ]
    for r in sweep:
        lines.append(
            f"| {r['vehicles_per_hour']:g} | {r['vehicles']} | "
            + " | ".join(f"{r['windows_per_hour'][m]:.0f}" for m in WINDOW_S)
            + f" | {r['windows_entered']} |"
        )
    return lines
