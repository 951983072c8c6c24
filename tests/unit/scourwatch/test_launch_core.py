"""The launcher's end of a run, without DDS: it holds every alert the locator published, however
late the wire delivers it, and does not wait once it does."""

import time

from msgs_schema.records import Alert
from scourwatch.graph import launch
from scourwatch.graph.launch import wait_for_alerts
from scourwatch.graph.monitor import RunResult


def alert(pass_id: int) -> Alert:
    return Alert(
        pass_id=pass_id, supports=["pier"], depths_m={"pier": 1.0}, depth_sigma_m={"pier": 0.1},
        shifts_percent={"M6": -3.0}, sensors_used=["S1"], confidence=0.9, stamp=1.0,
        window_start_s=0.0, window_end_s=1.0,
    )  # fmt: skip


class LateWire:
    """A monitor whose alert (and the locator's status) arrive after ``delay_s`` of spinning."""

    def __init__(self, result: RunResult, delay_s: float, status: tuple[int, int]) -> None:
        self.result, self.t0, self.delay_s, self.status = result, time.monotonic(), delay_s, status

    def spin(self, seconds: float) -> None:
        time.sleep(seconds)
        if time.monotonic() - self.t0 >= self.delay_s and not self.result.alerts:
            self.result.alerts.append(alert(2))
            self.result.locator_counts = self.status


def test_an_alert_repaired_seconds_after_the_modes_is_kept():
    result = RunResult(windows={0: {}, 1: {}, 2: {}})
    t0 = time.monotonic()
    wait_for_alerts(LateWire(result, 3.2, (3, 1)), result)  # type: ignore[arg-type]
    waited = time.monotonic() - t0
    assert [a.pass_id for a in result.alerts] == [2]
    assert 3.2 <= waited < 3.2 + 3.0  # returned once the counts matched, not at ALERT_WAIT_S


def test_no_alert_reported_returns_at_once_and_a_silent_locator_is_given_up_on(monkeypatch):
    result = RunResult(windows={0: {}, 1: {}}, locator_counts=(2, 0))
    t0 = time.monotonic()
    wait_for_alerts(LateWire(result, 99.0, (2, 0)), result)  # type: ignore[arg-type]
    assert time.monotonic() - t0 < 0.5 and result.alerts == []
    monkeypatch.setattr(launch, "ALERT_WAIT_S", 0.6)
    result = RunResult(windows={0: {}, 1: {}}, locator_counts=(1, 0))  # the last pass's status lost
    t0 = time.monotonic()
    wait_for_alerts(LateWire(result, 99.0, (2, 0)), result)  # type: ignore[arg-type]
    assert 0.6 <= time.monotonic() - t0 < 1.5


class DecidingWire(LateWire):
    """The locator's status counts the last pass (its modes are out) while its decision is still
    being taken; the alert follows ``delay_s`` later."""

    def spin(self, seconds: float) -> None:
        time.sleep(seconds)
        if time.monotonic() - self.t0 >= self.delay_s and not self.result.alerts:
            self.result.alerts.append(alert(1))
            self.result.locator_counts, self.result.decisions_pending = self.status, 0


def test_a_pass_reported_before_its_alert_is_waited_for_while_its_decision_is_pending():
    """CI (graph, isolated host): the run ended with the locator's ALERT in its log and none
    heard, on a status that counted the pass but not yet its alert."""
    result = RunResult(windows={0: {}, 1: {}}, locator_counts=(2, 0), decisions_pending=1)
    wait_for_alerts(DecidingWire(result, 0.5, (2, 1)), result)  # type: ignore[arg-type]
    assert [a.pass_id for a in result.alerts] == [1] and result.alerts_unheard == 0


def test_alerts_the_locator_published_and_the_run_never_heard_are_said(monkeypatch, capsys):
    from scourwatch.cli.graph import run_status

    monkeypatch.setattr(launch, "ALERT_WAIT_S", 0.3)
    result = RunResult(windows={0: {}, 1: {}}, locator_counts=(2, 1))
    wait_for_alerts(LateWire(result, 99.0, (2, 1)), result)  # type: ignore[arg-type]
    assert result.alerts_unheard == 1
    assert run_status(result, "LOGS") == 1
    err = capsys.readouterr().err
    assert "published 1 alert(s) and this run heard 0" in err and "LOGS" in err
