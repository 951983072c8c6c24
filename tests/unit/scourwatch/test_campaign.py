"""``scourwatch campaign`` (issue 14): a short campaign end to end through the CLI, its results
contract, seeded reproducibility, and clear errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bridge_model.config import ConfigError
from scour_sim_node.site import SiteConfig
from scourwatch.cli import main
from scourwatch.studies.campaign import CampaignConfig, ScourEvent, run_campaign
from scourwatch.studies.campaign_results import save

KEYS = (
    "days",
    "windows_used",
    "false_alarms",
    "alerts",
    "event",
    "detection_delay_days",
    "frequency_range_percent",
)


@pytest.fixture(scope="module")
def pier_campaign(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("campaign")
    code = main(
        ["campaign", "--site", "sites/continental.yaml", "--days", "14", "--start-day-of-year", "160",
         "--windows-per-day", "3", "--train-days", "6", "--scour-event", "pier:2:8:1", "--seed", "5",
         "--library-passes", "6", "--workers", "2", "--out", str(out), "--quiet"]
    )  # fmt: skip
    assert code == 0
    return out, json.loads((out / "results.json").read_text())


def test_campaign_results_contract_and_a_pier_event_located(pier_campaign: tuple[Path, dict]) -> None:
    out, res = pier_campaign
    for key in KEYS:
        assert key in res
    assert res["days"] == 14 and res["windows_used"] == 42
    assert res["event"] == {
        "support": "pier", "depth_m": 2.0, "start_day": 8.0, "ramp_days": 1.0,
        "day_reaches_0_5m": 8.25, "day_reaches_1m": 8.5,
    }  # fmt: skip
    assert res["false_alarms"] == 0
    assert res["detection_delay_days"]["1m"] is not None and res["detection_delay_days"]["1m"] <= 2.0
    first = res["depth_at_first_alert"]
    assert abs(first["alerted_m"] - first["true_m"]) < 0.5
    assert all(a["day"] >= 8.0 for a in res["alerts"])
    # a summer fortnight moves the world's frequencies, and the report shows it
    assert set(res["frequency_range_percent"]) == {"M1", "M2", "M3", "M4", "M5", "M6"}
    assert res["frequency_range_percent"]["M2"] > 0.1
    for name in ("report.md", "weather.png", "control.png", "scatter.png", "models.png", "windows.json"):
        assert (out / name).stat().st_size > 0
    assert "hinge-lag" in (out / "report.md").read_text()


def test_same_seed_same_windows_whatever_the_worker_count(
    pier_campaign: tuple[Path, dict], tmp_path: Path
) -> None:
    _, res = pier_campaign
    cfg = CampaignConfig(
        SiteConfig.from_yaml("sites/continental.yaml"), days=14, seed=5, start_day_of_year=160,
        windows_per_day=3, train_days=6, event=ScourEvent("pier", 2, 8, 1), library_passes=6,
    )  # fmt: skip
    again = save(run_campaign(cfg, workers=1), tmp_path)
    assert again["alerts"] == res["alerts"]  # to the last digit: the same windows, decided alike
    assert again["frequency_range_percent"] == res["frequency_range_percent"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scour-event", "pier:1"], "SUPPORT:DEPTH_M:START_DAY:RAMP_DAYS"),
        (["--scour-event", "deck:1:10:2"], "choose lhs, pier, rhs"),
        (["--scour-event", "pier:1:3:2"], "inside the training period"),
        (["--days", "0"], "days = 0"),
    ],
)
def test_bad_campaigns_get_one_line_errors(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = {
        "--site": "sites/mild.yaml",
        "--days": "20",
        "--seed": "1",
        "--out": str(tmp_path),
        "--train-days": "5",
    }
    for k in args[::2]:
        base.pop(k, None)
    argv = ["campaign", *[x for kv in base.items() for x in kv], *args]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_site_file_missing_keys_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "site.yaml"
    bad.write_text("mean_c: 3\n")
    assert main(["campaign", "--site", str(bad), "--days", "5", "--seed", "1", "--out", str(tmp_path)]) == 2
    assert "missing annual_amplitude_c" in capsys.readouterr().err
    with pytest.raises(ConfigError):
        ScourEvent("pier", -1, 3, 1)


def test_study_report_counts_detection_from_the_thaw_where_the_alarm_was_suspended(tmp_path: Path) -> None:
    from scourwatch.studies.campaign_study import detected, write_report

    def event(name: str, delay: float, thaw: float | None, alerted: float, true: float) -> dict:
        return {
            "name": name, "event": {"support": "pier"},
            "detection_delay_days": {"0.5m": delay, "1m": delay},
            "detection_delay_from_thaw_days": thaw,
            "depth_at_first_alert": {"alerted_m": alerted, "true_m": true, "wrong_support_alerts_before": 0},
        }  # fmt: skip

    summer = event("event_summer_pier_1", 0.4, None, 0.55, 0.6)
    winter = event("event_winter_pier_1", 60.0, 1.5, 1.02, 1.0)  # found 1.5 d after the thaw
    late = event("event_winter_pier_2", 60.0, 9.0, 1.0, 1.0)
    wrong_depth = event("event_summer_pier_2", 0.0, None, 1.6, 0.9)
    assert detected(summer)[:2] == (True, True)
    assert detected(winter) == (True, True, 1.5)
    assert detected(late)[0] is False
    assert detected(wrong_depth)[:2] == (True, False)
    text = write_report([summer, winter, late, wrong_depth], tmp_path, 1.0, {"healthy": [], "events": [1, 2]})
    assert "| summer | pier | 2 | **2/2** |" in text and "| winter | pier | 2 | **1/2** |" in text
    assert (tmp_path / "report.md").read_text() == text
