"""The same passes at several sensor noise densities: one study per density, decided alike."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from scourwatch.studies import parallel
from scourwatch.studies.decisions import Outcome, decide_point
from scourwatch.studies.stats import departure_detection, summary
from scourwatch.studies.study import JobResult, Runner, StudyConfig, run_study


@dataclass
class SweepPoint:
    """One noise density of a sweep: the study at that density, decided."""

    noise_density_ug: float
    results: list[JobResult]
    outcomes: list[Outcome]

    def summary(self) -> dict[str, Any]:
        s = summary(self.outcomes)
        return {
            "noise_density_ug": self.noise_density_ug,
            "located_per_depth": s["located_per_depth"],
            "located_continuous": s["located_continuous"],
            "healthy_passes": s["healthy_passes"],
            "false_alarms": s["false_alarms"],
            "false_alarm_ci95": s["false_alarm_ci95"],
            "depth_error": s["depth_error"].get("all", {}),
            "departures": departure_detection(self.results),
        }


def run_sweep(
    config: StudyConfig,
    densities: list[float],
    runner: Runner | None = None,
    progress: bool = True,
    workers: int | None = None,
) -> list[SweepPoint]:
    """The same passes (same seed: same speeds, roads, trucks, depths, noise seeds) at each noise
    density on every channel, each with its own baseline: which accelerometer a bridge needs. The
    passes of every density first, then the decisions, one density per process (each is one
    bridge's sequence, serial within)."""
    configs = [
        dataclasses.replace(config, noise_density_ug=d, compare_methods=False, ssi=False) for d in densities
    ]
    runs = []
    for cfg in configs:
        if progress:
            print(f"noise density {cfg.noise_density_ug:g} µg/√Hz", flush=True)
        runs.append(run_study(cfg, runner, progress=progress))
    decided = parallel.map_list(decide_point, list(zip(runs, configs, strict=True)), workers)
    return [SweepPoint(c.noise_density_ug, r, o) for c, r, o in zip(configs, runs, decided, strict=True)]
