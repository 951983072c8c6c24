"""The seed ledger: a seed is fresh only if the ledger never saw it, and every run is entered."""

from __future__ import annotations

import json

from scourwatch.studies import provenance


def test_a_seed_is_fresh_until_a_run_is_entered_and_then_says_how_it_was_used(tmp_path):
    ledger = tmp_path / "seeds.json"
    assert provenance.used_before([5, 6], ledger) == {}
    assert "seeds 5, 6 fresh" in provenance.freshness([5, 6], ledger)
    provenance.record([5], "tuning", "scourwatch study --seed 5", ledger)
    line = provenance.freshness([5, 6], ledger)
    assert "seed 6 fresh" in line and "seed 5 used before (tuning by scourwatch study --seed 5" in line
    assert "5 fresh" not in line
    uses = json.loads(ledger.read_text())["uses"]
    assert [(u["seed"], u["role"]) for u in uses] == [(5, "tuning")] and uses[0]["commit"]


def test_the_committed_ledger_reads_and_names_every_committed_reports_seed():
    committed = provenance.ROOT / "docs" / "seeds.json"
    seeds = {u.seed for u in provenance.read(committed)}
    assert {0, 1, 2026, 2027, 201, 301, 310}.issubset(seeds)
    for u in provenance.read(committed):
        assert u.role in provenance.ROLES and u.tool and u.date


def test_a_bad_role_or_a_corrupt_ledger_is_one_clear_error(tmp_path):
    import pytest

    with pytest.raises(ValueError, match="seed role"):
        provenance.record([1], "whatever", "x", tmp_path / "s.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a seed ledger"):
        provenance.read(bad)


def test_no_committed_report_calls_a_seed_fresh_that_the_ledger_shows_used_before():
    """A report's "fresh seed N" or "never used before" must agree with the ledger: no other tool
    used N before the report (on an earlier day, or at all where the report names no date)."""
    import re

    uses = provenance.read(provenance.ROOT / "docs" / "seeds.json")
    for report in sorted((provenance.ROOT / "docs").rglob("report.md")):
        text = report.read_text()
        assert "not used before" not in text and "never used before" not in text, report
        for m in re.finditer(r"fresh seed (\d+)", text):
            rel = str(report.relative_to(provenance.ROOT).parent)
            others = [u for u in uses if u.seed == int(m[1]) and rel not in u.tool]
            assert not others, (report, m[0], others)
