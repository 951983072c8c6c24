"""A location confirmed by its alarm's own run: where an alert needs ``persist`` alarming windows in
a row, it names a support set only if each of those windows, located on its own, named that set.

Why: the alarm pooled ``persist`` windows, but the location came from the last one alone, so at
small depths (a campaign's first tenth of a metre, where one window's odds of 10:1 are a coin
with a bias) one unlucky window sent the alert to an unscoured support: a campaign event's first
naming alert then named the pier, 0.11 m of LHS scour later named right in every alert after it.
Where the windows disagree (or one of them could not tell), the alert still comes, its location
undetermined between what the windows said (the candidates), so no alarm is lost, only an
unconfirmed name. ``persist`` 1 (a pass's own alarm) is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from msgs_schema.records import set_title


class Located(Protocol):
    """What of a window's result (``locate.WindowResult``) the confirmation reads and rewrites."""

    supports: list[str]
    candidates: list[list[str]]
    undetermined: str
    depths_m: dict[str, float]
    depth_sigma_m: dict[str, float]
    depth_sigma_parts_m: dict[str, tuple[float, float]]
    confidence: float


def claim(result: Located) -> list[list[str]]:
    """What one located window says: its named set, or the sets it was undetermined between."""
    return [list(result.supports)] if result.supports else [list(c) for c in result.candidates]


@dataclass
class AlarmRun:
    """The located claims of the alarming windows in a row so far (the last ``persist``)."""

    claims: list[list[list[str]]] = field(default_factory=list)

    def reset(self) -> None:
        self.claims.clear()

    def add(self, said: list[list[str]], persist: int) -> None:
        self.claims = [*self.claims, said][-persist:]

    def confirm(self, result: Located, titles: dict[str, str], m1: str) -> None:
        """Leave ``result`` naming its set if every window of the run named it; else make its
        location undetermined between the sets the run's windows said (best-known first)."""
        if not result.supports or all(c == [list(result.supports)] for c in self.claims):
            return
        sets: list[list[str]] = []
        for said in [[list(result.supports)], *reversed(self.claims[:-1])]:
            sets += [s for s in said if s not in sets]
        named = sum(c == [list(result.supports)] for c in self.claims)
        result.candidates = sets
        result.undetermined = (
            f"scour alarm ({m1}) but location not confirmed: {set_title(result.supports, titles)} named"
            f" in {named} of the last {len(self.claims)} alarming windows"
            + (f"; between {' and '.join(set_title(s, titles) for s in sets)}" if len(sets) > 1 else "")
        )
        result.supports = []
        result.depths_m, result.depth_sigma_m, result.depth_sigma_parts_m = {}, {}, {}
        result.confidence = 0.0
