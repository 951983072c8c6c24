"""Progress that reads well on a terminal and in a log file.

On a terminal: a tqdm bar. Anywhere else (CI logs, ``make … | tee``): a plain line at every tenth
of the work, because a bar redrawn with carriage returns becomes one endless line in a log.
"""

from __future__ import annotations

import sys
import time
from typing import IO, Any


class LineProgress:
    """tqdm's ``update``/``write``/context-manager surface, printing whole lines."""

    def __init__(self, total: int, desc: str, unit: str, file: IO[str], steps: int = 10) -> None:
        self.total, self.desc, self.unit, self.file = max(int(total), 0), desc, unit, file
        self.n = 0
        self._next = 1
        self._steps = steps
        self._t0 = time.monotonic()

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.total <= 0:
            return
        while self.n * self._steps >= self._next * self.total and self._next <= self._steps:
            pct = 100 * self._next // self._steps
            elapsed = time.monotonic() - self._t0
            line = f"{self.desc}: {self.n}/{self.total} {self.unit} ({pct} %, {elapsed:.0f} s)"
            print(line, file=self.file, flush=True)
            self._next += 1

    def write(self, text: str) -> None:
        print(text, file=self.file, flush=True)

    def close(self) -> None:
        pass

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def progress(total: int, desc: str, unit: str = "it", file: IO[str] | None = None, disable: bool = False,
             **tqdm_kwargs: Any) -> Any:  # fmt: skip
    """A tqdm bar on a terminal, a LineProgress elsewhere; a silent one with ``disable``."""
    out = file or sys.stderr
    if disable:
        return LineProgress(0, desc, unit, out)
    if getattr(out, "isatty", lambda: False)():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit=unit, file=out, **tqdm_kwargs)
    return LineProgress(total, desc, unit, out)
