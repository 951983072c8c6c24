"""Which sensors the locator waits for, without ROS: offline, back, never heard, the node stalled;
and the hold-then-judge trust gate of --secure."""

from dataclasses import dataclass

from locator_node.liveness import NEVER_HEARD_S, STALL_S, Liveness
from locator_node.trust_gate import HELD_BLOCKS, NO_IDENTITY_S, TrustGate

SENSORS = ("S1", "S2", "S3", "S4")
FS = 1000.0


def talk(live, now, sensors, pass_id=0, end=1000):
    for s in sensors:
        live.heard(s, pass_id, end, FS, now)


def test_a_sensor_left_behind_goes_offline_and_comes_back():
    live = Liveness(SENSORS, offline_after_s=1.5, now=0.0)
    talk(live, 0.0, SENSORS)
    talk(live, 2.0, ("S1", "S3", "S4"), end=4000)  # S2 silent, the others 3 s of signal ahead
    live.clock(2.0)
    notes = live.find_offline(2.0, (), lambda: live.online())
    assert notes == ["S2 offline (no data for 2.0 s); locating with S1, S3, S4"]
    assert live.online() == ["S1", "S3", "S4"] and live.absent() == {"S2": "offline"}
    assert live.heard("S2", 0, 4100, FS, 2.5) == "S2 back online" and live.online() == list(SENSORS)


def test_silence_alone_is_not_loss_while_the_others_have_not_moved_on():
    live = Liveness(SENSORS, offline_after_s=1.5, now=0.0)
    talk(live, 0.0, SENSORS)
    talk(live, 2.0, ("S1", "S3", "S4"), end=2500)  # only 1.5 s of signal ahead (< OFFLINE_LEAD_S)
    assert live.find_offline(2.0, (), live.online) == []


def test_a_sensor_never_heard_is_offline_only_after_never_heard_s():
    live = Liveness(SENSORS, offline_after_s=1.5, now=0.0)
    for t in range(int(NEVER_HEARD_S) + 2):
        talk(live, float(t), ("S1", "S2", "S3"), end=1000 * (t + 1))
        live.clock(float(t))
        found = live.find_offline(float(t), (), live.online)
        assert (found != []) == (t > NEVER_HEARD_S), (t, found)
    assert live.offline == {"S4"}


def test_a_stalled_node_does_not_time_its_sensors_out():
    live = Liveness(SENSORS, offline_after_s=1.5, now=0.0)
    talk(live, 0.0, SENSORS)
    live.clock(0.0)
    talk(live, 0.1, ("S1",), end=9000)
    live.clock(0.5 + STALL_S + 3.0)  # the timer came 5 s late: the node was stalled
    assert live.find_offline(0.5 + STALL_S + 3.0, (), live.online) == []
    assert live.since(0.0, live.resumed + 1.0) == 1.0


def test_refused_sensors_are_skipped_and_never_leave_none_online():
    live = Liveness(SENSORS, offline_after_s=1.5, now=0.0)
    assert live.online(refused={"S1"}) == ["S2", "S3", "S4"]
    assert live.absent(refused={"S1"}) == {"S1": "untrusted"}
    live.offline = {"S2", "S3", "S4"}
    assert live.online(refused={"S1"}) == ["S2", "S3", "S4"]  # never none
    assert live.absent(refused={"S2"})["S2"] == "untrusted"  # the better reason wins


@dataclass
class Certificate:
    certificate_pem: str


class FakeTrust:
    """Stands in for msgs_schema.identity.Trust: hosts named 'bad' are refused."""

    def __init__(self):
        self.changed = False

    def check(self, msg):
        return "revoked" if msg.certificate_pem == "bad" else None

    def refresh(self):
        changed, self.changed = self.changed, False
        return changed


def test_blocks_are_held_until_the_identity_then_released_in_order(monkeypatch):
    monkeypatch.setattr("msgs_schema.identity.host_of", lambda pem: f"host-{pem}")
    gate = TrustGate(FakeTrust(), SENSORS)
    assert [gate.admit("S1", k, now=0.0) for k in range(3)] == [False] * 3
    v = gate.on_identity("S1", Certificate("good"))
    assert v is not None and v.released == [0, 1, 2] and not v.refused
    assert gate.admit("S1", 3, now=1.0) and gate.host_status("S1") == "host-good"
    assert gate.on_identity("S9", Certificate("good")) is None  # not a sensor of the bridge


def test_a_refused_host_is_dropped_and_a_silent_one_refused_after_no_identity_s():
    gate = TrustGate(FakeTrust(), SENSORS)
    for k in range(HELD_BLOCKS + 10):
        gate.admit("S2", k, now=0.0)
    assert len(gate.held["S2"]) == HELD_BLOCKS and gate.held["S2"][0] == 10  # the oldest went
    v = gate.on_identity("S2", Certificate("bad"))
    assert v is not None and v.refused and v.note == "untrusted: revoked" and "S2" not in gate.held
    assert gate.host_status("S2") == "untrusted: revoked"
    assert not gate.admit("S2", 0, now=1.0) and "S2" not in gate.held  # refused: not even held
    gate.admit("S3", 0, now=0.0)
    assert gate.check(NO_IDENTITY_S - 0.1, resumed=0.0) == []
    (late,) = gate.check(NO_IDENTITY_S + 0.1, resumed=0.0)
    assert late.sensor == "S3" and late.refused and "no host identity announced" in late.note
