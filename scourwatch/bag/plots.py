"""Plots from a recorded bag: per-sensor spectra of each free-vibration window (paper Fig. 12) and
the frequency shift per mode and sensor for every pass (paper Fig. 13)."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from bridge_model.names import SENSOR_NAMES
from scourwatch.bag.rosbag2 import BagError, decoded


def plot_bag(bag: Path, out: Path) -> list[Path]:
    """Window spectra per sensor (Fig. 12) and frequency shifts per mode (Fig. 13) of a bag."""
    sensors = SENSOR_NAMES
    blocks, fs, t0, windows = _read_passes(bag, sensors)
    if not windows:
        raise BagError(f"{bag}: no /scour/modes messages to plot (was the locator running?)")
    out.mkdir(parents=True, exist_ok=True)
    return [
        _plot_window_spectra(bag, out, sensors, blocks, fs, t0, windows),
        _plot_shifts(bag, out, sensors, windows),
    ]


def _read_passes(
    bag: Path, sensors: tuple[str, ...]
) -> tuple[Any, dict[int, float], dict[int, float], dict[int, Any]]:
    """Per (pass, sensor) the blocks by first index; per pass its rate, sample-0 time and modes message."""
    msgs = decoded(bag, [f"/bridge/sensor/{s}" for s in sensors] + ["/scour/modes"])
    blocks: dict[tuple[int, str], dict[int, np.ndarray]] = defaultdict(dict)
    fs: dict[int, float] = {}
    t0: dict[int, float] = {}
    windows: dict[int, Any] = {}
    for topic, m in msgs:
        if topic == "/scour/modes":
            windows[m.pass_id] = m
        else:
            blocks[(m.pass_id, m.sensor_id)][m.first_index] = np.asarray(m.accel, dtype=float)
            fs[m.pass_id] = m.sample_rate_hz
            stamp = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            t0.setdefault(m.pass_id, stamp - m.first_index / m.sample_rate_hz)
    return blocks, fs, t0, windows


def _plot_window_spectra(
    bag: Path,
    out: Path,
    sensors: tuple[str, ...],
    blocks: Any,
    fs: dict[int, float],
    t0: dict[int, float],
    windows: dict[int, Any],
) -> Path:
    plt = _pyplot()
    passes = sorted(windows)
    fig, axes = plt.subplots(len(sensors), 1, figsize=(11, 2.6 * len(sensors)), sharex=True)
    for pid in passes:
        w = windows[pid]
        rate = fs.get(pid, 1000.0)
        for j, s in enumerate(sensors):
            parts = blocks.get((pid, s), {})
            if not parts or pid not in t0:
                continue
            first = min(parts)
            x = np.concatenate([parts[k] for k in sorted(parts)])
            start = round((w.window_start_s - t0[pid]) * rate) - first
            seg = x[max(0, start) : max(0, start) + round((w.window_end_s - w.window_start_s) * rate)]
            if seg.size < 16:
                continue
            spec = np.abs(np.fft.rfft(seg - seg.mean()))
            f = np.fft.rfftfreq(seg.size, 1.0 / rate)
            sel = f <= 20
            axes[j].plot(f[sel], spec[sel] / max(spec[sel].max(), 1e-30), lw=0.8, label=f"pass {pid}")
    for j, s in enumerate(sensors):
        axes[j].set_ylabel(f"{s}\nnormalised |FFT|")
        axes[j].grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("frequency (Hz)")
    axes[0].set_title(f"Free-vibration spectra per pass (paper Fig. 12) — {bag.name}")
    fig.tight_layout()
    path = out / "window_spectra.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _plot_shifts(bag: Path, out: Path, sensors: tuple[str, ...], windows: dict[int, Any]) -> Path:
    plt = _pyplot()
    modes = ("M1", "M4", "M5", "M6")
    # Baseline passes have no shift yet: only passes with some shift get a bar and a legend entry.
    passes = [
        p
        for p in sorted(windows)
        if any(e.valid and math.isfinite(e.shift_percent) and e.mode in modes for e in windows[p].estimates)
    ]
    left_out = sorted(set(windows) - set(passes))
    fig, axes = plt.subplots(1, len(sensors), figsize=(14, 4), sharey=True)
    width = 0.8 / max(len(passes), 1)
    for j, s in enumerate(sensors):
        ax = axes[j]
        for n, pid in enumerate(passes):
            shifts = {e.mode: e.shift_percent for e in windows[pid].estimates if e.sensor_id == s and e.valid}
            vals = [shifts.get(m, math.nan) for m in modes]
            ax.bar(np.arange(len(modes)) + n * width, vals, width, label=f"pass {pid}", color=f"C{n % 10}")
            tracked = {e.mode for e in windows[pid].estimates if e.sensor_id == s}
            for i, v in enumerate(vals):
                if math.isnan(v) and modes[i] in tracked:  # tracked here, not identified: not a 0 % bar
                    ax.text(i + n * width, 0, "×", ha="center", va="bottom", fontsize=7, color=f"C{n % 10}")
        ax.set_xticks(np.arange(len(modes)) + 0.4 - width / 2, modes)
        ax.set_title(s)
        ax.axhline(0, color="k", lw=0.6)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("frequency shift from the baseline (%)")
    if passes:
        axes[-1].legend(fontsize=8)
    note = (
        f"; passes {', '.join(map(str, left_out))} have no shift (baseline or not decided)"
        if left_out
        else ""
    )
    fig.suptitle(
        f"Frequency shift per mode and sensor (paper Fig. 13) — {bag.name}{note}; × = not identified"
    )
    fig.tight_layout()
    path = out / "frequency_shifts.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
