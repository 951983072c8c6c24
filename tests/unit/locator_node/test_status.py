"""What the locator says about itself, without ROS: its tally, status level, the learnt report."""

from types import SimpleNamespace

from locator_node.identify import ModalEstimate
from locator_node.status import Tally, estimate_fields, learnt_report, level_and_message, window_reasons


def test_the_tally_counts_windows_and_keeps_the_last_problem_and_twenty_notes():
    t = Tally()
    t.decided("pass 0", True, "S1, S2", [], undecided=False)
    t.decided("pass 1", False, "S1", ["S2: gap"], undecided=True)
    t.flagged("window 2", "M4 window cut", quiet=True)
    assert t.values() == {"windows": 3, "windows_with_problems": 2, "windows_undecided": 1, "alerts": 0}
    assert t.last_problem == "pass 1: used S1; S2: gap" and t.last_window == t.last_problem
    t.flagged("pass 3", "no departure", quiet=False)
    assert t.last_problem == t.last_window == "pass 3: no departure"
    for k in range(25):
        t.note(f"n{k}")
    assert len(t.notes) == 20 and t.notes[-1] == "n24"


def test_the_status_says_offline_first_then_the_last_problem_then_the_last_note():
    assert level_and_message([], "", []) == (0, "ok")
    assert level_and_message([], "", ["S2 back online"]) == (1, "S2 back online")
    assert level_and_message([], "pass 3: gap", ["x"]) == (1, "pass 3: gap")
    assert level_and_message(["S2", "S4"], "pass 3: gap", []) == (1, "offline: S2, S4")


def test_window_reasons_name_learning_undecided_and_a_mode_set_aside():
    r = SimpleNamespace(learning=True, undecided="", set_aside="")
    assert window_reasons(r, []) == (["learning baseline"], [])
    assert window_reasons(r, ["S1: gap"]) == (["S1: gap"], [])
    r = SimpleNamespace(learning=False, undecided="no scour state explains it", set_aside="M5@S3")
    reasons, notes = window_reasons(r, [])
    assert (
        reasons
        == notes
        == [
            "no scour state explains it",
            "M5@S3 set aside: no scour state explains it with the other modes",
        ]
    )


def test_an_estimate_becomes_the_message_fields():
    e = ModalEstimate(4.2, 0.01, 0.9, "pencil", 0.002, "M4", "S1", -1.5, -3.0)
    assert estimate_fields(e) == {
        "sensor_id": "S1", "mode": "M4", "frequency_hz": 4.2, "damping_ratio": 0.01, "quality": 0.9,
        "shift_percent": -1.5, "valid": True, "sigma_hz": 0.002, "z": -3.0,
    }  # fmt: skip


def test_a_baseline_that_cannot_be_saved_is_said_in_order(tmp_path):
    saved = []
    baseline = SimpleNamespace(compensation=None, save=lambda p: saved.append(p))
    loc = SimpleNamespace(screened={"M4@S1": [3]}, update=None, compensation=None, baseline=baseline)
    ok = learnt_report(loc, str(tmp_path / "deep" / "b.json"))
    assert ok == [
        ("note", "baseline: M4@S1: 1 window(s) dropped, > 5 % from the median"),
        ("info", "baseline learnt; no model update (the design model is used)"),
        ("info", f"baseline learnt and saved to {tmp_path / 'deep' / 'b.json'}"),
    ]
    assert saved == [str(tmp_path / "deep" / "b.json")]
    blocker = tmp_path / "file"
    blocker.write_text("")
    kind, text = learnt_report(loc, str(blocker / "b.json"))[-1]
    assert kind == "note" and text.startswith(f"baseline learnt but not saved to {blocker / 'b.json'}")
    assert len(learnt_report(loc)) == 2  # no file asked for: nothing said of saving
