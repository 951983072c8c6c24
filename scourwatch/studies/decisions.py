"""A study's decisions: each bridge's baseline learnt from its passes, then every test pass decided
by the locator the graph runs (one bridge per worker, in pass order)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from bridge_model.names import SUPPORTS
from locator_node.identify import ModalEstimate
from locator_node.locate import PLAN
from scourwatch.studies import parallel
from scourwatch.studies.study import Job, JobResult, StudyConfig, study_locator


# -- decisions -----------------------------------------------------------------------------------
@dataclass
class Outcome:
    job: Job
    location: str
    supports: list[str]
    depths_m: dict[str, float]
    depth_sigma_m: dict[str, float]
    confidence: float
    z_scores: dict[str, float]
    shifts_percent: dict[str, float]
    error: str = ""
    undecided: str = ""
    """Why the locator gave no decision, or why its alarm was no alert (``WindowResult.undecided``)."""
    located_without_m6: bool | None = None
    """0.5 m at the pier only: located again with M6 withheld (does M6 carry the location?)."""
    fitted: dict[str, float] = field(default_factory=dict)
    """The factors the locator's model update found for this pass's bridge."""
    runner_up: list[str] = field(default_factory=list)
    log10_odds: float = math.nan
    """log10 odds of the named set (or the best candidate) against ``runner_up``."""
    candidates: list[list[str]] = field(default_factory=list)
    """Location undetermined: the sets the alert was between."""
    depth_sigma_parts_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Per support: the fit's own σ and the soil conventions' spread (WindowResult's)."""

    @property
    def scoured(self) -> set[str]:
        return {s for s, d in zip(SUPPORTS, self.job.depths_m, strict=True) if d > 0}

    @property
    def alerted(self) -> bool:
        return self.location not in ("none", "error")

    @property
    def names_unscoured(self) -> bool:
        """The worst failure: the alert sends someone to a support that is not scoured."""
        return bool(set(self.supports) - self.scoured)

    @property
    def correct(self) -> bool:
        return self.location == self.job.location and (
            self.location != "several"
            or set(self.supports) == {s for s, d in zip(SUPPORTS, self.job.depths_m, strict=True) if d > 0}
        )


def decide(
    results: list[JobResult], config: StudyConfig, method: str = "pencil", workers: int | None = None
) -> list[Outcome]:
    """Per bridge: its baseline from its healthy passes (and the model updated to it), then each
    of its test passes through the locator's decision. Bridges are independent, so they are
    decided in parallel (fork); the outcomes come back in pass order."""
    by_bridge: dict[int, list[JobResult]] = {}
    for r in results:
        by_bridge.setdefault(r.job.bridge, []).append(r)
    parts = parallel.map_list(_decide_bridge, [(rs, config, method) for rs in by_bridge.values()], workers)
    outcomes = [o for part in parts for o in part]
    return sorted(outcomes, key=lambda o: o.job.index)


def _decide_bridge(args: tuple[list[JobResult], StudyConfig, str]) -> list[Outcome]:
    results, config, method = args
    loc = study_locator(config, method)

    def found(r: JobResult) -> list[ModalEstimate | None]:
        return r.estimates[method]

    outcomes = []
    for r in results:
        if r.error:
            if r.job.role == "test":
                outcomes.append(Outcome(r.job, "error", [], {}, {}, 0.0, {}, {}, r.error))
            continue
        if r.job.role == "baseline":
            loc.decide(found(r))
            continue
        loc.reset_persistence()  # passes of the study are independent bridges in time
        res = loc.decide(found(r))
        without_m6 = None
        if r.job.location == "pier" and not r.job.continuous and r.job.depths_m[1] == 0.5:
            blind = [None if m.mode == "M6" else e for m, e in zip(PLAN, found(r), strict=True)]
            loc.reset_persistence()
            without_m6 = loc.decide(blind).location == "pier"
        outcomes.append(
            Outcome(
                r.job,
                res.location,
                res.supports,
                res.depths_m,
                res.depth_sigma_m,
                res.confidence,
                res.z_scores,
                res.shifts_percent,
                undecided=res.undecided or res.undetermined,
                located_without_m6=without_m6,
                fitted=dict(loc.update.factors) if loc.update else {},
                runner_up=list(res.runner_up),
                log10_odds=res.log10_odds,
                candidates=[list(c) for c in res.candidates],
                depth_sigma_parts_m=dict(res.depth_sigma_parts_m),
            )
        )
    return outcomes


CONTINUOUS_BINS_M: tuple[tuple[float, float], ...] = ((0.25, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 5.0))


def decide_point(args: tuple[list[JobResult], StudyConfig]) -> list[Outcome]:
    results, config = args
    return decide(results, config, workers=1)
