"""The ±1σ coverage of a study's located depths for candidate ``depth_sigma_scale`` values, read
from the studies' ``results.json`` (no re-simulation): how the locator's scale is chosen on tuning
seeds, never on the report's.

    python -m tools.sigma_scale out/study-5101/results.json out/study-5104/results.json

Each located support's reported σ is ``hypot(scale × fit σ, conventions' spread)``
(``locator_node.locate``); the parts are kept per outcome, so any scale can be tried on the same
decisions. A tuning study's seed must be in the ledger as ``tuning`` (``docs/seeds.json``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from bridge_model.names import SUPPORTS


def errors_and_parts(results: dict[str, Any]) -> list[tuple[float, float, float]]:
    """(depth error m, fit σ m, conventions' spread m) for every scoured support of every pass
    located correctly (``decisions.Outcome.correct``), the study's ±1σ population."""
    out = []
    for o in results["outcomes"]:
        if o["truth"] == "none" or o["located"] != o["truth"]:
            continue
        scoured = {s for s, d in zip(SUPPORTS, o["depths_m"], strict=True) if d > 0}
        if o["located"] == "several" and set(o["supports"]) != scoured:
            continue
        for s, d in zip(SUPPORTS, o["depths_m"], strict=True):
            if d > 0:
                fit, spread = o["depth_sigma_parts_m"].get(s, (math.nan, math.nan))
                out.append((o["depth_estimate_m"].get(s, 0.0) - d, fit, spread))
    return out


def coverage(rows: list[tuple[float, float, float]], scale: float) -> float:
    """Share of ``rows`` whose |error| is within hypot(scale × fit, spread)."""
    a = np.array(rows, dtype=float)
    sigma = np.nan_to_num(np.hypot(scale * a[:, 1], a[:, 2]))
    return float(np.mean(np.abs(a[:, 0]) <= sigma))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.sigma_scale", description=__doc__.split("\n\n")[0])
    p.add_argument("results", nargs="+", type=Path, help="tuning studies' results.json")
    p.add_argument("--scales", type=float, nargs="+", default=[0.1, 0.12, 0.14, 0.16, 0.18, 0.2, 0.25])
    args = p.parse_args(argv)
    per: dict[str, list[tuple[float, float, float]]] = {}
    for path in args.results:
        try:
            res = json.loads(path.read_text())
            per[f"seed {res['config']['seed']}"] = errors_and_parts(res)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            print(f"sigma_scale: {path}: not a study's results.json ({exc!r})", file=sys.stderr)
            return 2
    per["pooled"] = [r for rows in per.values() for r in rows]
    print("scale | " + " | ".join(f"{k} (n={len(v)})" for k, v in per.items()))
    for scale in args.scales:
        print(f"{scale:g} | " + " | ".join(f"{100 * coverage(v, scale):.1f} %" for v in per.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
