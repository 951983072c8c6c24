"""Faults a deployed sensor meets, injected on purpose so the graph can be tested against them.

A sensor node given a fault plan (its ``faults`` parameter: a JSON list) applies it to its own
output: to the noisy samples (NaN, a stuck or clipped channel), to the blocks on the wire (a gap,
a duplicate, two blocks out of order, a clock jump in the stamps), to its departure report (missed,
or reported twice), or to the process itself (a crash, which the launcher must restart). Pure: no
rclpy; deterministic (a plan is data, the same plan gives the same stream).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

SAMPLE_FAULTS = ("nan", "stuck", "clip")
WIRE_FAULTS = ("gap", "duplicate", "out_of_order", "clock_jump")
EVENT_FAULTS = ("miss_departure", "double_departure", "crash")
KINDS = SAMPLE_FAULTS + WIRE_FAULTS + EVENT_FAULTS
FAULT_KEYS: tuple[str, ...] = ("at_s", "duration_s", "value")
"""A fault's optional fields besides its kind and pass (a scenario's ``faults`` entries)."""


@dataclass(frozen=True)
class Fault:
    kind: str
    pass_id: int
    at_s: float = 10.0
    """Where in the pass (s from its sample 0) the fault starts."""
    duration_s: float = 1.0
    """How long a sample fault or a gap lasts, s."""
    value: float = 0.3
    """clip: the limit as a fraction of the largest |sample| of the block where the fault starts;
    clock_jump: the jump, s."""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"fault kind {self.kind!r}: choose one of {', '.join(KINDS)}")
        if isinstance(self.pass_id, bool) or not isinstance(self.pass_id, int) or self.pass_id < 0:
            raise ValueError(f"fault pass_id = {self.pass_id!r}: must be an integer ≥ 0")
        for name in ("at_s", "duration_s", "value"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"fault {name} = {v!r}: must be a finite number")
        if self.at_s < 0 or self.duration_s <= 0:
            raise ValueError(
                f"fault at_s = {self.at_s}, duration_s = {self.duration_s}: need at_s ≥ 0, duration_s > 0"
            )


def parse_faults(text: str) -> list[Fault]:
    """The ``faults`` parameter: '' or a JSON list of {kind, pass_id, at_s?, duration_s?, value?}."""
    if not text.strip():
        return []
    try:
        items = json.loads(text)
    except ValueError as exc:
        raise ValueError(f"faults: not valid JSON: {exc}") from None
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        raise ValueError("faults: expected a JSON list of objects")
    out = []
    for i in items:
        unknown = set(i) - {"kind", "pass_id", "at_s", "duration_s", "value"}
        if unknown:
            raise ValueError(f"faults: unknown key {sorted(unknown)[0]!r}")
        out.append(Fault(**i))
    return out


@dataclass
class OutBlock:
    first_index: int
    samples: NDArray[np.float64]
    stamp_offset_s: float = 0.0
    """Added to the block's header stamp (a clock jump)."""


class FaultPlan:
    """Applies a sensor's faults to its stream, block by block."""

    def __init__(self, faults: list[Fault], fs: float) -> None:
        self.faults = list(faults)
        self.fs = fs
        self._held: dict[int, OutBlock] = {}
        self._stuck_value: dict[int, float] = {}
        self._clip_level: dict[int, float] = {}
        self._done: set[int] = set()

    def _span(self, f: Fault) -> tuple[int, int]:
        a = round(f.at_s * self.fs)
        return a, a + max(1, round(f.duration_s * self.fs))

    def of(self, pass_id: int, kind: str) -> list[Fault]:
        return [f for f in self.faults if f.pass_id == pass_id and f.kind == kind]

    def crash_due(self, pass_id: int, first_index: int) -> bool:
        return any(round(f.at_s * self.fs) <= first_index for f in self.of(pass_id, "crash"))

    def samples(self, pass_id: int, first_index: int, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """The sample faults (NaN, stuck, clipped) on one block of noisy samples."""
        x = np.array(x, dtype=np.float64)
        idx = first_index + np.arange(x.size)
        for k, f in enumerate(self.faults):
            if f.pass_id != pass_id or f.kind not in SAMPLE_FAULTS:
                continue
            a, b = self._span(f)
            sel = (idx >= a) & (idx < b)
            if f.kind == "clip":
                # Clipped at a fraction of the amplitude the channel has where the fault starts
                # (a sensor whose range suddenly shrank): the limit is reached again and again.
                if k not in self._clip_level and sel.any():
                    self._clip_level[k] = f.value * float(np.max(np.abs(x[np.flatnonzero(sel)[0] :])))
                if k in self._clip_level:
                    c = self._clip_level[k]
                    x[sel] = np.clip(x[sel], -c, c)
            elif sel.any():
                if f.kind == "nan":
                    x[sel] = np.nan
                else:  # stuck: the channel holds the value it had when it stuck
                    v = self._stuck_value.setdefault(k, float(x[np.flatnonzero(sel)[0]]))
                    x[sel] = v
        return x

    def wire(self, pass_id: int, block: OutBlock) -> list[OutBlock]:
        """What goes on the wire for one block: none (gap), two (duplicate, or a held block
        released after its successor), shifted stamps (clock jump)."""
        lo, hi = block.first_index, block.first_index + block.samples.size
        for f in self.of(pass_id, "clock_jump"):
            if lo >= round(f.at_s * self.fs):
                block.stamp_offset_s += f.value
        for f in self.of(pass_id, "gap"):
            a, b = self._span(f)
            if lo < b and hi > a:
                return []
        out: list[OutBlock] = []
        for k, f in enumerate(self.faults):
            if f.pass_id != pass_id or k in self._done:
                continue
            a = round(f.at_s * self.fs)
            if f.kind == "duplicate" and lo >= a:
                self._done.add(k)
                return [block, OutBlock(block.first_index, block.samples.copy(), block.stamp_offset_s)]
            if f.kind == "out_of_order" and lo >= a:
                self._done.add(k)
                self._held[k] = block
                return []
        out.append(block)
        for k in list(self._held):
            out.append(self._held.pop(k))  # the held block arrives after its successor
        return out
