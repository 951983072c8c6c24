"""The any-bridge probe: its cases, its refusal of a bridge without sensors, one short trial."""

from __future__ import annotations

from tests.support.paths import ROOT
from tools.bridge_trial import main, parse_case, run_trial


def test_cases_read_as_support_depths():
    assert parse_case("none") == {}
    assert parse_case("p2=1.5") == {"p2": 1.5}
    assert parse_case("west=1+east=0.5") == {"west": 1.0, "east": 0.5}


def test_a_bridge_without_sensors_is_one_line_and_exit_2(capsys):
    assert main(["--bridge", str(ROOT / "bridges" / "three_span.yaml"), "--passes", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no sensors" in err[0]


def test_a_short_trial_counts_every_window_once():
    out = run_trial(ROOT / "bridges" / "three_span_instrumented.yaml", 1.0, 2, 1, [{}, {"p2": 2.0}], seed=9)
    assert out["bridge"] == "three-span example" and len(out["cases"]) == 2
    for c in out["cases"]:
        assert c["windows"] == 1
        assert c["located"] + c["wrong_support"] + c["undetermined"] <= c["alarmed"] <= 1
    assert out["cases"][0]["located"] == out["cases"][0]["wrong_support"] == 0  # nothing to name
    seen = out["identified"]["left_to_right"]
    assert seen["windows"] == 2 + 2 and set(seen["local_modes"]) == {"west", "p1", "p2", "east"}
    assert all(0 <= n <= seen["windows"] for n in seen["local_modes"].values())
