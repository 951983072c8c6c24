"""The alert record against its message: the location codes are the message's constants, and a
bridge file's support is named in full (LOCATION_SUPPORT with its name), never mistaken for one
of the paper's three."""

import math

import pytest

from msgs_schema.records import LOCATION_CODE, SUPPORT_CODE, Alert, location_code

msg = pytest.importorskip("scour_msgs.msg", reason="scour_msgs is built by make install")


def test_every_location_code_is_the_messages_constant():
    constants = {k[len("LOCATION_") :].lower(): getattr(msg.ScourAlert, k) for k in dir(msg.ScourAlert)}
    constants = {k: v for k, v in constants.items() if isinstance(v, int) and k.islower()}
    assert constants == {**LOCATION_CODE, "support": SUPPORT_CODE}


def test_a_bridge_files_support_is_sent_by_its_name():
    from builtin_interfaces.msg import Time

    from scourwatch.live.echo import alert_plain

    alert = Alert(3, ["p2"], {"p2": 1.4}, {"p2": 0.2}, {"M1": -3.0, "p2": -4.5}, confidence=0.99)
    out = alert.to_msg(msg.ScourAlert, Time(sec=10))
    assert out.location == msg.ScourAlert.LOCATION_SUPPORT == location_code("p2")
    assert location_code("pier") == msg.ScourAlert.LOCATION_PIER  # the paper's codes unchanged
    back = Alert.from_msg(out)
    assert back.supports == ["p2"] and back.location == "p2" and math.isclose(back.depths_m["p2"], 1.4)
    plain = alert_plain(out)
    assert plain["location"] == SUPPORT_CODE and plain["location_name"] == "p2"
    assert "scour at p2 (p2 1.40 ± 0.20 m)" in alert.text()
