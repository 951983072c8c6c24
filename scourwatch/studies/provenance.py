"""Where a committed artefact came from: the code it was made by, and the seeds it was made on.

The seed ledger (``docs/seeds.json``, committed) lists every seed a study, sweep, campaign, soak,
traffic run or benchmark was ever made on, with its role, the tool, the commit and the date. Tools
append to it as they run (``record``) and call a seed *fresh* only when the ledger has never seen
it (``used_before``): a report's header is generated from the ledger, never typed by hand. Roles:
``tuning`` (a setting was chosen on it), ``report`` (a committed report was made on it), ``test``
(a test or smoke run), ``bench``.
"""

from __future__ import annotations

import datetime
import json
import os
import subprocess
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LEDGER = Path(os.environ.get("SCOURWATCH_SEED_LEDGER", ROOT / "docs" / "seeds.json"))
"""The committed ledger ($SCOURWATCH_SEED_LEDGER moves it: tests write their own)."""
ROLES = ("tuning", "report", "test", "bench")


def code_version() -> str:
    """The commit the running code came from (and whether the tree had changes), for staleness.
    Changes under docs/ (the committed artefacts, the seed ledger a run itself appends to) are
    not changes of the code."""
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)docs"],
            cwd=ROOT, capture_output=True, text=True, timeout=10,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "commit unknown (not a git checkout)"
    if not sha:
        return "commit unknown (not a git checkout)"
    return f"commit {sha}" + (" with local changes" if dirty else "")


@dataclass(frozen=True)
class Use:
    """One seed's use by one tool."""

    seed: int
    role: str
    tool: str
    """The command and what it made, e.g. 'scourwatch study --truth random (docs/study)'."""
    commit: str
    date: str


def read(path: Path | None = None) -> list[Use]:
    """Every use in the ledger (none when it does not exist yet)."""
    path = path or LEDGER
    if not path.exists():
        return []
    try:
        rows = json.loads(path.read_text())["uses"]
        return [
            Use(int(r["seed"]), str(r["role"]), str(r["tool"]), str(r["commit"]), str(r["date"]))
            for r in rows
        ]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a seed ledger ({exc!r})") from None


def used_before(seeds: Iterable[int], path: Path | None = None) -> dict[int, list[Use]]:
    """The earlier uses of each of ``seeds`` that the ledger holds (a seed absent here is fresh)."""
    wanted = set(seeds)
    out: dict[int, list[Use]] = {}
    for u in read(path):
        if u.seed in wanted:
            out.setdefault(u.seed, []).append(u)
    return out


def record(seeds: Iterable[int], role: str, tool: str, path: Path | None = None) -> list[Use]:
    """Append one use per seed (at the running code's commit, today) and return them."""
    if role not in ROLES:
        raise ValueError(f"seed role {role!r}: choose among {', '.join(ROLES)}")
    path = path or LEDGER
    uses = read(path)
    today = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d")
    new = [Use(int(s), role, tool, code_version(), today) for s in seeds]
    path.parent.mkdir(parents=True, exist_ok=True)
    about = "Every seed a study, sweep, campaign, soak, traffic run or benchmark was made on"
    about += " (scourwatch.studies.provenance): a seed is fresh only if it is not listed here."
    if path.exists():
        about = json.loads(path.read_text()).get("about", about)
    doc = {"about": about, "uses": [asdict(u) for u in [*uses, *new]]}
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return new


def freshness(seeds: Iterable[int], path: Path | None = None) -> str:
    """One sentence for a report's header: which seeds are fresh, which were used before and how."""
    seeds = list(seeds)
    before = used_before(seeds, path)
    fresh = [s for s in seeds if s not in before]
    parts = []
    if fresh:
        listed = ", ".join(map(str, fresh))
        parts.append(f"seed{'s' if len(fresh) > 1 else ''} {listed} fresh (not in the ledger before)")
    for s, uses in sorted(before.items()):
        how = "; ".join(f"{u.role} by {u.tool} at {u.commit}, {u.date}" for u in uses)
        parts.append(f"seed {s} used before ({how})")
    return "Seeds (docs/seeds.json): " + "; ".join(parts) + "."
