"""Issue 17 (part): alerts signed by the locator's Ed25519 key; every change, a missing or foreign
signature, an untrusted signer gives a verdict that is never "trusted"."""

from __future__ import annotations

import copy
import json
import math
from types import SimpleNamespace

import pytest

from msgs_schema import signing
from msgs_schema.records import Alert


def _msg(**over):
    alert = Alert(
        pass_id=7, supports=["pier"], depths_m={"pier": 1.02}, depth_sigma_m={"pier": 0.05},
        shifts_percent={"M1": -2.1, "M4": 0.3, "M5": -0.1, "M6": -0.7}, sensors_used=["S1", "S2", "S4"],
        confidence=0.99, stamp=1821.9, window_start_s=1805.9, window_end_s=1821.9,
        windows_per_hour={"M1": 58.0, "M6": 100.8},
    )  # fmt: skip

    class Msg(SimpleNamespace):
        pass

    def factory():
        m = Msg()
        m.header = SimpleNamespace(stamp=None, frame_id="")
        return m

    msg = alert.to_msg(factory, SimpleNamespace(sec=1821, nanosec=900_000_000))
    for k, v in over.items():
        setattr(msg, k, v)
    return msg


def test_a_signed_alert_verifies_and_any_changed_field_does_not():
    key = signing.new_key()
    trusted = {"hub": key.public_key()}
    msg = _msg()
    sig = signing.sign(msg, key, "hub")
    assert len(sig) == 64
    v = signing.verify(msg, "hub", sig, trusted)
    assert v.trusted and v.label() == "TRUSTED (signed by hub)"
    changes = {
        "pass_id": 8, "location": 1, "supports": ["lhs"], "modes": ["M1", "M4", "M5", "M7"],
        "shifts_percent": [-2.1, 0.3, -0.1, -0.70000001], "sensors_used": ["S1"], "confidence": 0.5,
        "depths_m": [1.5], "depth_sigma_m": [0.5], "window_start_s": 0.0, "window_end_s": math.nan,
        "window_modes": ["M1", "M4"], "windows_per_hour": [58.0, 100.9],
    }  # fmt: skip
    for field, value in changes.items():
        forged = copy.deepcopy(msg)
        setattr(forged, field, value)
        verdict = signing.verify(forged, "hub", sig, trusted)
        assert not verdict.trusted and "bad signature" in verdict.reason, field
    late = copy.deepcopy(msg)
    late.header.stamp = SimpleNamespace(sec=1822, nanosec=900_000_000)
    assert not signing.verify(late, "hub", sig, trusted).trusted  # a replay under another time


def test_unsigned_foreign_and_misnamed_signatures_are_untrusted():
    key, rogue = signing.new_key(), signing.new_key()
    trusted = {"hub": key.public_key()}
    msg = _msg()
    assert signing.verify(msg, "", b"", trusted).reason == "unsigned"
    assert (
        "not a trusted signer"
        in signing.verify(msg, "rogue", signing.sign(msg, rogue, "rogue"), trusted).reason
    )
    # the rogue claims to be the hub: its key does not match the hub's
    assert "bad signature" in signing.verify(msg, "hub", signing.sign(msg, rogue, "hub"), trusted).reason
    # the hub's own signature moved to another signer's name does not verify either
    trusted["s1"] = key.public_key()
    assert not signing.verify(msg, "s1", signing.sign(msg, key, "hub"), trusted).trusted
    assert "64" in signing.verify(msg, "hub", b"\x00" * 10, trusted).reason
    label = signing.verify(msg, "", b"", trusted).label()
    assert label.startswith("UNTRUSTED") and "not a scour alert" in label


def test_the_signed_bytes_are_a_fixed_layout_a_reader_can_recompute():
    """The layout is the contract between the locator and any reader: pinned here byte for byte
    for one field, and independent of dict order or float spelling."""
    a = signing.signed_bytes(_msg(), "hub")
    assert a.startswith(signing.DOMAIN_TAG + b"\x03\x00\x00\x00hub")
    assert signing.signed_bytes(_msg(), "hub") == a
    assert signing.signed_bytes(_msg(confidence=0.99 + 1e-17), "hub") == a  # the same double
    assert signing.signed_bytes(_msg(confidence=math.nextafter(0.99, 1)), "hub") != a


def test_trusted_signers_load_from_json_with_clear_errors(tmp_path):
    key = signing.new_key()
    good = tmp_path / "alert_signers.json"
    good.write_text(json.dumps({"hub": signing.public_b64(key)}))
    assert signing.verify(_msg(), "hub", signing.sign(_msg(), key, "hub"), signing.load_trusted(good)).trusted
    bad = tmp_path / "bad.json"
    for text, match in (
        ("[1]", "a mapping"),
        ('{"hub": "abc"}', "not an Ed25519 public key"),
        ("{", "cannot read"),
    ):
        bad.write_text(text)
        with pytest.raises(ValueError, match=match):
            signing.load_trusted(bad)
    with pytest.raises(ValueError, match="cannot read"):
        signing.load_trusted(tmp_path / "none.json")
