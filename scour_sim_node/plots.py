"""Plots of one simulated pass, after the paper's Figs. 3, 7, 8, 10 and 11."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scour_sim_node.vbi import Pass, PassResult


def _pyplot():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def amplitude_spectrum(x: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Single-sided FFT amplitude of each column of x (mean removed)."""
    x = np.asarray(x, dtype=float)
    x = x - x.mean(axis=0)
    spec = np.abs(np.fft.rfft(x, axis=0)) * 2.0 / len(x)
    return np.asarray(np.fft.rfftfreq(len(x), dt), dtype=np.float64), spec


def plot_pass(p: Pass, r: PassResult, out: Path, eigen_hz: dict[str, float] | None = None) -> list[Path]:
    """The pass's sensor histories, spectra and road/tyre forces as PNGs in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    title = f"{p.spec.speed_kmh:g} km/h, road {p.spec.road_class}, seed {p.spec.seed}, scour " + ", ".join(
        f"{k} {v:g} m" for k, v in p.spec.scour.as_dict().items()
    )

    def mark_modes(ax, fmax: float) -> None:  # type: ignore[no-untyped-def]
        for m, f in (eigen_hz or {}).items():
            if f <= fmax:
                ax.axvline(f, color="0.6", ls=":", lw=0.8)
                ax.text(f, ax.get_ylim()[1], m, fontsize=7, ha="center", va="bottom", color="0.4")

    return [
        _plot_histories(p, r, out, title, mark_modes),
        _plot_spectra(p, r, out, title, mark_modes),
        _plot_vehicle_road(p, r, out, title, mark_modes),
    ]


def _plot_histories(p: Pass, r: PassResult, out: Path, title: str, mark_modes: Any) -> Path:
    """Fig. 7: displacement and acceleration histories while the truck is on the bridge (+2 s)."""
    plt = _pyplot()
    names = [s.name for s in p.sim.sensors]
    dt = p.sim.dt
    t_on, t_dep = r.meta["front_enters_s"], r.departure_time
    i_on, i_dep = round(t_on / dt), round(t_dep / dt)
    sl = slice(i_on, min(i_dep + int(2.0 / dt), len(r.t)))
    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    for j, n in enumerate(names):
        axes[0].plot(r.t[sl] - t_on, r.disp[sl, j] * 1e3, label=n, lw=0.9)
    axes[0].set_ylabel("horizontal displacement (mm)")
    for j in (0, 2):
        axes[1].plot(r.t[sl] - t_on, r.accel[sl, j], label=names[j], lw=0.6)
    for j in (1, 3):
        axes[2].plot(r.t[sl] - t_on, r.accel[sl, j], label=names[j], lw=0.6)
    axes[1].set_ylabel("acceleration (m/s²)")
    axes[2].set_ylabel("acceleration (m/s²)")
    axes[2].set_xlabel("time since the front axle entered the bridge (s)")
    for ax in axes:
        ax.axvline(t_dep - t_on, color="k", ls="--", lw=0.8)
        ax.legend(loc="upper right")
        ax.grid(alpha=0.3)
    axes[0].set_title(f"Sensor responses (paper Fig. 7) — {title}; -- rear axle leaves")
    fig.tight_layout()
    path = out / "histories.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _plot_spectra(p: Pass, r: PassResult, out: Path, title: str, mark_modes: Any) -> Path:
    """Figs. 8, 10, 11: spectra of the forced part, forced + free, and free only."""
    plt = _pyplot()
    names = [s.name for s in p.sim.sensors]
    dt = p.sim.dt
    t_on, t_dep = r.meta["front_enters_s"], r.departure_time
    i_on, i_dep = round(t_on / dt), round(t_dep / dt)
    forced = r.accel[i_on:i_dep]
    free = r.accel[i_dep:]
    both = r.accel[i_on:]
    fig, axes = plt.subplots(len(names), 1, figsize=(11, 2.6 * len(names)), sharex=True)
    for j, n in enumerate(names):
        ax = axes[j]
        for seg, lab in ((forced, "forced (on the bridge)"), (both, "forced + free"), (free, "free only")):
            if len(seg) > 8:
                f, a = amplitude_spectrum(seg[:, j], dt)
                sel = f <= 25
                ax.plot(f[sel], a[sel] / max(a[sel].max(), 1e-30), lw=0.8, label=lab)
        ax.set_ylabel(f"{n}\nnormalised |FFT|")
        ax.grid(alpha=0.3)
        mark_modes(ax, 25)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("frequency (Hz)")
    axes[0].set_title(f"Acceleration spectra (paper Figs. 8, 10, 11) — {title}", pad=14)
    fig.tight_layout()
    path = out / "spectra.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _plot_vehicle_road(p: Pass, r: PassResult, out: Path, title: str, mark_modes: Any) -> Path:
    """The road profile under the axles and the tyre forces (VBI)."""
    plt = _pyplot()
    i_dep = round(r.departure_time / p.sim.dt)
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.5))
    axes[0].plot(p.road.x, p.road.heights_m * 1e3, lw=0.7, color="C0")
    axes[0].axvspan(0, p.bridge_config.geometry.deck_length_m, color="C1", alpha=0.15, label="bridge deck")
    axes[0].set_xlabel("position along the road (m)")
    axes[0].set_ylabel("road height (mm)")
    axes[0].set_title(f"ISO 8608 road profile, class {p.spec.road_class} (paper Fig. 3)")
    axes[0].legend()
    sl = slice(0, i_dep + 1)
    for i, lab in enumerate(("front axle", "rear axle")):
        axes[1].plot(r.axle_x[sl, i], r.contact_force[sl, i] / 1e3, lw=0.8, label=lab)
        axes[1].axhline(p.vehicle.static_axle_loads[i] / 1e3, color=f"C{i}", ls=":", lw=0.8)
    axes[1].axvspan(0, p.bridge_config.geometry.deck_length_m, color="C1", alpha=0.15)
    axes[1].set_xlabel("axle position (m)")
    axes[1].set_ylabel("tyre force on the surface (kN)")
    axes[1].set_title("Vehicle–bridge interaction: tyre forces (dotted: static axle loads)")
    axes[1].legend()
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = out / "vehicle_road.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
