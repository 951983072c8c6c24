"""Issue 14's evidence: healthy years on both sites and scour events in summer and winter, many
seeds, one report (``make campaigns`` → docs/campaign/report.md).

* Healthy years: 365 days, 8 windows a day, from 1 May (the training month is past the thaw; the
  winter lies inside the year), 28 training days, on each site and seed: false alarms per
  compensation model and the world's frequency range.
* Events on the continental site: 1 m at the LHS abutment, the pier and the RHS abutment, ramped
  over 10 days, starting at the end of June (summer) or mid-January (winter: frozen ground, the
  alarm suspended until the locator's frost index says the thaw is through), per seed: the delay
  from reaching 0.5 m (or from the thaw) to the first alert naming the support, and the depth then.

Campaigns run two at a time, one core each; every campaign is the CLI's own ``run_campaign``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from scour_sim_node.site import SHIPPED, SiteConfig
from scourwatch.studies import parallel
from scourwatch.studies.campaign import CampaignConfig, ScourEvent, run_campaign
from scourwatch.studies.campaign_results import results_json
from scourwatch.studies.provenance import code_version
from scourwatch.studies.stats import clopper_pearson

ROOT = Path(__file__).resolve().parents[2]
SITES = SHIPPED
SEASONS = {
    # start day of year, campaign days, event start (campaign day), windows a day
    "summer": (150.0, 55, 35.0, 4),
    "winter": (274.0, 240, 106.0, 2),
}
"""Summer: 31 May start, scour from 5 July, 4 windows a day. Winter: 1 October start, scour from
15 January into frozen ground, 240 days (to the end of May: 200, to mid-April, left 3 of 10 seeds'
locators still suspended), 2 windows a day
(the months of suspension cost windows, not information)."""
LIBRARY_SEED = 2026
DELAY_TARGET_DAYS = 7.0
DEPTH_TARGET_M = 0.5


def _site(name: str) -> SiteConfig:
    return SiteConfig.from_yaml(ROOT / "sites" / f"{name}.yaml")


def healthy_configs(seeds: list[int], sites: tuple[str, ...] = SITES) -> list[tuple[str, CampaignConfig]]:
    return [
        (
            f"healthy_{site}_{seed}",
            CampaignConfig(_site(site), 365, seed, 120.0, 8, None, 28.0, library_seed=LIBRARY_SEED),
        )
        for site in sites
        for seed in seeds
    ]


def event_configs(
    seeds: list[int], depth_m: float = 1.0, ramp_days: float = 10.0
) -> list[tuple[str, CampaignConfig]]:
    out = []
    for season, (doy, days, start, w) in SEASONS.items():
        for support in ("lhs", "pier", "rhs"):
            for seed in seeds:
                out.append(
                    (
                        f"event_{season}_{support}_{seed}",
                        CampaignConfig(
                            _site("continental"),
                            days,
                            seed,
                            doy,
                            w,
                            ScourEvent(support, depth_m, start, ramp_days),
                            28.0,
                            library_seed=LIBRARY_SEED,
                            locate_after_found=False,
                        ),
                    )
                )
    return out


def _run_one(args: tuple[str, CampaignConfig, str]) -> dict[str, Any]:
    name, config, out = args
    t0 = time.perf_counter()
    try:
        res = results_json(run_campaign(config, workers=1))
    except Exception as exc:  # reported in the study, never dropped
        res = {"error": f"{type(exc).__name__}: {exc}"}
    res["name"] = name
    res["wall_s"] = time.perf_counter() - t0
    res["code"] = code_version()
    path = Path(out) / f"{name}.json"
    path.write_text(json.dumps(res, indent=1, default=float))
    return res


def run(configs: list[tuple[str, CampaignConfig]], out: Path, workers: int = 2) -> list[dict[str, Any]]:
    out.mkdir(parents=True, exist_ok=True)
    todo, done = [], []
    for n, c in configs:
        kept = _kept(out / f"{n}.json", c)
        if kept is None:
            todo.append((n, c, str(out)))
        else:
            done.append(kept)
    if done:
        print(f"{len(done)} campaigns already in {out} (kept)", file=sys.stderr)
    t0 = time.perf_counter()
    for k, res in enumerate(parallel.imap(_run_one, todo, workers)):
        done.append(res)
        print(
            f"[{k + 1}/{len(todo)}] {res['name']}: {res.get('error') or _line(res)}"
            f" ({res['wall_s']:.0f} s,"
            f" {time.perf_counter() - t0:.0f} s in all)",
            file=sys.stderr,
            flush=True,
        )
    order = {n: i for i, (n, _) in enumerate(configs)}
    return sorted(done, key=lambda r: order.get(r["name"], 1 << 30))


def _kept(path: Path, config: CampaignConfig) -> dict[str, Any] | None:
    """A campaign run before, if it ran this configuration (else None: run it again, say why)."""
    if not path.exists():
        return None
    res: dict[str, Any] = json.loads(path.read_text())
    want: dict[str, Any] = {
        "days": config.days,
        "start_day_of_year": config.start_day_of_year,
        "windows_per_day": config.windows_per_day,
        "seed": config.seed,
        "train_days": config.train_days,
    }
    differ: dict[str, tuple[Any, Any]] = {k: (res.get(k), v) for k, v in want.items() if res.get(k) != v}
    if res.get("code") != code_version():  # a report is made at one commit: a run of other code is not kept
        differ["code"] = (res.get("code"), code_version())
    if differ or res.get("error"):
        why = res.get("error") or ", ".join(f"{k} {a} → {b}" for k, (a, b) in differ.items())
        print(f"{path.name}: run again ({why})", file=sys.stderr)
        return None
    return res


def _line(res: dict[str, Any]) -> str:
    if res.get("event"):
        return (
            f"delay {res['detection_delay_days']} from-thaw {res.get('detection_delay_from_thaw_days')},"
            f" depth {res['depth_at_first_alert']}"
        )
    return (
        ", ".join(f"{m} {v['alarm_windows_before_event']}" for m, v in res["models"].items())
        + " alarm windows"
    )


def detected(res: dict[str, Any]) -> tuple[bool, bool, float | None]:
    """(alerted within 7 days of 0.5 m — or of the thaw where suspended —, depth within 0.5 m, delay);
    an event told wrongly first (an unscoured support named before the scoured one) is not located."""
    if (
        res.get("error")
        or res.get("depth_at_first_alert") is None
        or (res.get("told") or {}).get("told_wrongly")
    ):
        return False, False, None
    delay = res["detection_delay_days"]["0.5m"]
    thaw = res.get("detection_delay_from_thaw_days")
    d = thaw if thaw is not None else delay
    first = res["depth_at_first_alert"]
    depth_ok = first["alerted_m"] is not None and abs(first["alerted_m"] - first["true_m"]) <= DEPTH_TARGET_M
    return d is not None and d <= DELAY_TARGET_DAYS, depth_ok, d


def write_report(
    results: list[dict[str, Any]],
    out: Path,
    wall_s: float,
    seeds: dict[str, list[int]],
    missing: list[str] | None = None,
    seeds_line: str = "",
) -> str:
    healthy = [r for r in results if r["name"].startswith("healthy_")]
    events = [r for r in results if r["name"].startswith("event_")]
    codes = sorted({str(r.get("code", "unrecorded")) for r in results})
    lines = [
        "# Campaigns: a year on site, seasons against scour (issue 14)",
        "",
        "Generated by `make campaigns` (`scourwatch campaigns`) from the code at"
        f" {code_version()} (campaigns run at {', '.join(codes)});"
        f" healthy seeds {seeds['healthy']}, event seeds {seeds['events']}; {len(results)} campaigns in"
        f" {wall_s:.0f} s of campaign time.",
        "",
        seeds_line or "Seeds: not checked against the seed ledger.",
        "",
    ]
    if missing:
        lines += [
            f"**Not run (yet): {len(missing)} campaigns** — {', '.join(missing)}; `make campaigns` resumes.",
            "",
        ]
    lines += _healthy_table(healthy) + _event_table(events) + WINTER_NOTE
    text = "\n".join(lines)
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.md").write_text(text)
    (out / "summary.json").write_text(json.dumps(results, indent=1, default=float))
    return text


def _healthy_table(healthy: list[dict[str, Any]]) -> list[str]:
    lines = [
        "## Healthy years (365 days, 8 windows a day, from 1 May; 28 training days)",
        "",
        "| site | seed | windows | alerts (hinge-lag) | alarm windows: hinge-lag | pca"
        " | none (no compensation) |"
        " suspended (frost) | world range M1–M6, % | s/day |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in healthy:
        if r.get("error"):
            lines.append(f"| {r['name']} | – | error: {r['error']} |||||||")
            continue
        m = r["models"]
        rng = ", ".join(f"{k} {v:.1f}" for k, v in r["frequency_range_percent"].items())
        lines.append(
            f"| {r['site']} | {r['seed']} | {r['windows_used']} | **{r['false_alarms']}** |"
            f" {m['hinge-lag']['alarm_windows_before_event']} | {m['pca']['alarm_windows_before_event']} |"
            f" {m['none']['alarm_windows_before_event']} | {m['hinge-lag']['windows_suspended']} | {rng} |"
            f" {r['seconds_per_day']:.2f} |"
        )
    return lines


def _event_table(events: list[dict[str, Any]]) -> list[str]:
    """Per season × support: located, delays, wrong first alerts; then every alert's wrong share."""
    lines = ["", "## Scour events (continental site, 1 m ramped over 10 days)", ""]
    lines += [
        "| season | support | campaigns | alerted within 7 d (of 0.5 m or of the thaw) | 95 % CI |"
        " depth within 0.5 m | delay median (min … max), d | first alert named an unscoured support |"
        " alerts naming an unscoured support | still suspended at the end |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    all_alerts = all_wrong = 0
    for season in SEASONS:
        for support in ("lhs", "pier", "rhs"):
            rs = [r for r in events if r["name"].startswith(f"event_{season}_{support}_")]
            if rs:
                row, n_after, n_wrong = _event_row(season, support, rs)
                lines.append(row)
                all_alerts, all_wrong = all_alerts + n_after, all_wrong + n_wrong
    if all_alerts:
        lo, hi = clopper_pearson(all_wrong, all_alerts)
        lines += [
            "",
            f"Alerts after the scour began that named a support that was not scoured: {all_wrong} of"
            f" {all_alerts} ({100 * all_wrong / all_alerts:.1f} %, 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %)."
            " An event counts as located only from its first alert: if an alert naming an unscoured support"
            " came before the first naming the scoured one, the event was told wrongly and is not located."
            " Delays are signed: negative when the support was named before the scour reached 0.5 m.",
        ]
    return lines


def _event_row(season: str, support: str, rs: list[dict[str, Any]]) -> tuple[str, int, int]:
    """One season × support row, with its alerts after the start and those naming an unscoured support."""
    det = [detected(r) for r in rs]
    k = sum(1 for a, _, _ in det if a)
    kd = sum(1 for _, b, _ in det if b)
    delays = [d for _, _, d in det if d is not None]
    told = [r.get("told") or {} for r in rs]
    wrong = sum(bool(t.get("told_wrongly")) for t in told)
    n_after = sum(int(t.get("alerts_after_start", 0)) for t in told)
    n_wrong = sum(int(t.get("alerts_naming_unscoured", 0)) for t in told)
    # The alarm never unsuspended after 0.5 m: the thaw came after the campaign's end, so there was
    # nothing to be within 7 days of (a miss here; the campaign was too short).
    late = sum(
        1
        for r in rs
        if not r.get("error")
        and r.get("first_unsuspended_window_after_0_5m") is None
        and r.get("depth_at_first_alert") is None
    )
    lo, hi = clopper_pearson(k, len(rs))
    med = f"{np.median(delays):+.2f} ({min(delays):+.2f} … {max(delays):+.2f})" if delays else "–"
    row = (
        f"| {season} | {support} | {len(rs)} | **{k}/{len(rs)}** | {100 * lo:.0f}–{100 * hi:.0f} % |"
        f" {kd}/{len(rs)} | {med} | **{wrong}** | {n_wrong}/{n_after} | {late} |"
    )
    return row, n_after, n_wrong


WINTER_NOTE = [
    "",
    "Winter: the scour starts on 15 January into frozen ground; the locator's alarm is suspended"
    " until its own air thermometer says the ground has thawed (thawing degree-days since the frost"
    " began, paid back by later freezing ones, reach half the freezing degree-days; + 2 days),"
    " so the delay is counted from the first unsuspended window after"
    " the scour reached 0.5 m — what winter costs is that wait, in the column"
    ' `first_unsuspended_window_after_0_5m` of each campaign\'s JSON. "Still suspended at the end":'
    " the locator's frost index had not cleared by the campaign's last day (end of May), so the thaw"
    " came too late to be measured; those campaigns count as misses here.",
    "",
]


def _seeds_line(runs: Path, seeds: list[int], role: str) -> str:
    """The report's seed sentence, from the ledger as it stood when these runs began (kept beside
    the runs, so a resumed or report-only run says what the first one found)."""
    from scourwatch.studies import provenance

    kept = runs / "seeds_line.txt"
    if kept.exists():
        return kept.read_text().strip()
    line = provenance.freshness(seeds)
    provenance.record(seeds, role, "make campaigns (scourwatch campaigns)")
    runs.mkdir(parents=True, exist_ok=True)
    kept.write_text(line + "\n")
    return line


def study_campaigns(
    out: Path,
    runs: Path,
    healthy_seeds: list[int],
    event_seeds: list[int],
    seed_role: str = "report",
    workers: int = 2,
    sites: tuple[str, ...] = tuple(SITES),
    only: str = "all",
    report_only: bool = False,
) -> int:
    """Run (or resume) the campaigns and write the report; exit status 1 if any campaign failed.
    ``report_only``: write it from the campaigns already run (none run now)."""
    configs = []
    if only in ("healthy", "all"):
        configs += healthy_configs(healthy_seeds, sites)
    if only in ("events", "all"):
        configs += event_configs(event_seeds)
    t0 = time.perf_counter()
    seeds = {"healthy": healthy_seeds, "events": event_seeds}
    line = _seeds_line(runs, [*healthy_seeds, *event_seeds], seed_role)
    if report_only:
        kept = {n: _kept(runs / f"{n}.json", c) for n, c in configs}
        results = [r for r in kept.values() if r is not None]
        missing = [n for n, r in kept.items() if r is None]
        write_report(results, out, sum(float(r.get("wall_s", 0.0)) for r in results), seeds, missing, line)
    else:
        results = run(configs, runs, workers)
        write_report(results, out, time.perf_counter() - t0, seeds, seeds_line=line)
    print(f"wrote {out / 'report.md'}")
    return 0 if all(not r.get("error") for r in results) else 1
