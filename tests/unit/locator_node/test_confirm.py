"""An alert of ``persist`` windows names a set only when each of its windows named it
(locator_node.confirm); otherwise it comes undetermined between what they said."""

from locator_node.confirm import AlarmRun, claim
from locator_node.locate import WindowResult
from msgs_schema.records import SUPPORT_TITLES


def _located(*supports: str) -> WindowResult:
    r = WindowResult([], False, supports=list(supports), alarm=True)
    r.depths_m = {s: 0.3 for s in supports}
    r.depth_sigma_m = {s: 0.05 for s in supports}
    r.confidence = 0.99
    return r


def _undetermined(*sets: list[str]) -> WindowResult:
    return WindowResult([], False, alarm=True, candidates=[list(s) for s in sets], undetermined="odds 3 to 1")


def _run(*windows: WindowResult, persist: int = 2) -> AlarmRun:
    run = AlarmRun()
    for w in windows:
        run.add(claim(w), persist)
    return run


def test_a_set_every_window_named_is_named():
    last = _located("lhs")
    _run(_located("lhs"), last).confirm(last, SUPPORT_TITLES, "M1 -0.40 %")
    assert last.supports == ["lhs"] and last.depths_m == {"lhs": 0.3} and last.candidates == []


def test_a_set_the_window_before_did_not_name_is_undetermined_between_both():
    last = _located("lhs")
    _run(_located("pier"), last).confirm(last, SUPPORT_TITLES, "M1 -0.40 %")
    assert last.supports == [] and last.location == "undetermined"
    assert last.candidates == [["lhs"], ["pier"]] and last.depths_m == {} and last.confidence == 0.0
    assert "not confirmed: LHS abutment named in 1 of the last 2 alarming windows" in last.undetermined
    assert "between LHS abutment and pier" in last.undetermined


def test_after_an_undetermined_window_its_candidates_are_kept():
    last = _located("pier")
    _run(_undetermined(["pier"], ["rhs"]), last).confirm(last, SUPPORT_TITLES, "M1")
    assert last.supports == [] and last.candidates == [["pier"], ["rhs"]]


def test_after_a_window_that_said_nothing_the_one_set_is_the_only_candidate():
    last = _located("rhs")
    silent = WindowResult([], False, alarm=True, undecided="no scour state explains the shifts")
    _run(silent, last).confirm(last, SUPPORT_TITLES, "M1")
    assert last.supports == [] and last.candidates == [["rhs"]] and last.location == "undetermined"


def test_only_the_last_persist_windows_count():
    last = _located("lhs")
    run = _run(_located("pier"), _located("lhs"), _located("lhs"), last, persist=3)
    run.confirm(last, SUPPORT_TITLES, "M1")
    assert last.supports == ["lhs"]


def test_an_undetermined_window_is_left_as_it_is():
    last = _undetermined(["lhs"], ["pier"])
    _run(_located("lhs"), last).confirm(last, SUPPORT_TITLES, "M1")
    assert last.candidates == [["lhs"], ["pier"]] and last.undetermined == "odds 3 to 1"


def test_a_one_candidate_alert_reads_as_not_confirmed():
    from msgs_schema.records import Alert

    a = Alert(7, [], {}, {}, candidates=[["rhs"]], shifts_percent={"M1": -0.4})
    assert "location not confirmed (RHS abutment?)" in a.text()
