"""Tables and plots of modal results: the paper's Table 4, Fig. 4 (mode shapes) and Fig. 5."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bridge_model.config import BridgeConfig, ScourState, depths_dict
from bridge_model.fem.bridge import BridgeModel, assemble
from bridge_model.fem.modes import ModalSummary, Modes, solve_modes, summarise
from bridge_model.paper import CASES, MODE_NAMES, TABLE4_HZ


@dataclass(frozen=True)
class CaseResult:
    key: str
    title: str
    model: BridgeModel
    modes: Modes
    summary: ModalSummary


def solve_cases(config: BridgeConfig | None = None) -> list[CaseResult]:
    """The five cases of Table 4 (zero scour, A–D), each assembled and solved."""
    config = config or BridgeConfig()
    out = []
    for key, (title, scour) in CASES.items():
        model = assemble(config, scour)
        modes = solve_modes(model)
        out.append(CaseResult(key, title, model, modes, summarise(model, modes)))
    return out


def percent_change(f: float, f0: float) -> float:
    """Frequency change relative to the healthy value, % (negative = softer)."""
    return 100.0 * (f - f0) / f0


def table4_text(cases: list[CaseResult]) -> str:
    """Paper Table 4 layout, model vs paper with % error, then Fig. 5 as % change per mode."""
    head = f"{'case':<22}{'':>7}" + "".join(f"{m:>10}" for m in MODE_NAMES)
    lines = ["Table 4 — modal frequencies (Hz): model vs paper", head, "-" * len(head)]
    worst = 0.0
    for c in cases:
        f = [c.summary.frequencies_hz[m] for m in MODE_NAMES]
        p = TABLE4_HZ[c.key]
        err = [percent_change(a, b) for a, b in zip(f, p, strict=True)]
        worst = max(worst, *map(abs, err))
        lines.append(f"{c.title:<22}{'model':>7}" + "".join(f"{v:>10.4f}" for v in f))
        lines.append(f"{'':<22}{'paper':>7}" + "".join(f"{v:>10g}" for v in p))
        lines.append(f"{'':<22}{'error':>7}" + "".join(f"{v:>+9.3f}%" for v in err))
    lines.append(f"largest |error|: {worst:.3f} % over {len(cases) * len(MODE_NAMES)} values")
    lines.append(
        "DOFs (total / active): "
        + ", ".join(f"{c.key} {c.summary.dof_total}/{c.summary.dof_active}" for c in cases)
    )
    zero = cases[0]
    head5 = f"{'case':<22}" + "".join(f"{m:>16}" for m in MODE_NAMES)
    lines += ["", "Fig. 5 — % change from zero scour: model (paper)", head5, "-" * len(head5)]
    for c in cases[1:]:
        cells = []
        for i, m in enumerate(MODE_NAMES):
            dm = percent_change(c.summary.frequencies_hz[m], zero.summary.frequencies_hz[m])
            dp = percent_change(TABLE4_HZ[c.key][i], TABLE4_HZ["zero"][i])
            cells.append(f"{dm:+.2f} ({dp:+.1f})")
        lines.append(f"{c.title:<22}" + "".join(f"{x:>16}" for x in cells))
    a = zero.summary
    lines.append("")
    lines.append(
        f"Rayleigh damping (ζ = {zero.model.config.damping_ratio:g} on modes 1–2): "
        f"α = {a.rayleigh_alpha:.4f} 1/s, β = {a.rayleigh_beta:.4e} s"
    )
    return "\n".join(lines)


def single_case_text(model: BridgeModel, summary: ModalSummary, scour: ScourState) -> str:
    depths = ", ".join(f"{k} {v:g} m" for k, v in scour.as_dict().items())
    lines = [f"scour: {depths}   DOFs total {summary.dof_total}, active {summary.dof_active}"]
    for m in MODE_NAMES:
        lines.append(f"  {m}  {summary.frequencies_hz[m]:9.4f} Hz   {summary.dominant[m]}")
    return "\n".join(lines)


def node_displacements(model: BridgeModel, shape: NDArray[np.float64]) -> NDArray[np.float64]:
    """Expand an active-DOF vector to (n_nodes × 3): ux, uy, θ; restrained DOFs are zero."""
    full = np.zeros(3 * model.mesh.n_nodes)
    full[model.active] = shape
    return full.reshape(-1, 3)


def plot_mode_shapes(model: BridgeModel, modes: Modes, summary: ModalSummary, path: Path) -> Path:
    """Paper Fig. 4: the six labelled mode shapes drawn on the frame."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xy = model.mesh.xy
    fig, axes = plt.subplots(2, 3, figsize=(15, 6.5), sharex=True, sharey=True)
    for ax, m in zip(axes.ravel(), MODE_NAMES, strict=True):
        k = summary.index[m]
        u = node_displacements(model, modes.shapes[:, k])
        scale = 3.0 / max(np.abs(u[:, :2]).max(), 1e-30)
        for e in model.mesh.elements:
            ax.plot(xy[[e.i, e.j], 0], xy[[e.i, e.j], 1], color="0.8", lw=1)
            d = xy[[e.i, e.j]] + scale * u[[e.i, e.j], :2]
            ax.plot(d[:, 0], d[:, 1], color="C0", lw=1.6)
        for s in model.springs[::2]:
            ax.plot(*xy[s.node], marker=">", ms=2.5, color="C2", alpha=0.5, zorder=0)
        ax.axhline(0.0, color="C5", lw=0.8, ls="--")
        ax.set_title(f"{m}: {summary.frequencies_hz[m]:.3f} Hz ({summary.dominant[m].replace('_', ' ')})")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("x along deck (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel("elevation above pile heads (m)")
    depths = ", ".join(f"{k} {v:g} m" for k, v in depths_dict(model.scour).items())
    fig.suptitle(f"Mode shapes (scaled) — scour: {depths}; ▸ remaining spring pairs, -- ground")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_frequency_change(cases: list[CaseResult], path: Path) -> Path:
    """Paper Fig. 5: % change of M1…M6 for cases A–D, model bars with the paper's values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zero = cases[0]
    fig, ax = plt.subplots(figsize=(11, 5))
    width = 0.2
    x = np.arange(len(MODE_NAMES))
    for n, c in enumerate(cases[1:]):
        dm = [
            -percent_change(c.summary.frequencies_hz[m], zero.summary.frequencies_hz[m]) for m in MODE_NAMES
        ]
        dp = [-percent_change(TABLE4_HZ[c.key][i], TABLE4_HZ["zero"][i]) for i in range(len(MODE_NAMES))]
        pos = x + (n - 1.5) * width
        ax.bar(pos, dm, width, label=f"model {c.title}", color=f"C{n}")
        ax.plot(pos, dp, "k_", ms=12, mew=2, label="paper" if n == 0 else None)
    ax.set_xticks(x, MODE_NAMES)
    ax.set_xlabel("mode")
    ax.set_ylabel("frequency reduction from zero scour (%)")
    ax.set_title("Effect of 5 m scour location on modal frequencies (paper Fig. 5)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
