"""The launcher's lifecycle driver without DDS: fake service clients stand for the nodes. A node
whose services never appear is renewed (its process started again) before its bring-up fails,
and a node that answers is configured without being touched."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import pytest

pytest.importorskip("lifecycle_msgs", reason="lifecycle_msgs comes with ROS 2 (make install)")

from scourwatch.graph import lifecycle


@dataclass
class FakeFuture:
    value: Any

    def done(self) -> bool:
        return True

    def result(self) -> Any:
        return self.value


@dataclass
class FakeNode:
    """Service clients whose readiness each test sets: ``reachable`` names answer."""

    reachable: set[str] = field(default_factory=set)
    asked: list[str] = field(default_factory=list)

    def create_client(self, _kind: Any, service: str) -> Any:
        name = service.split("/")[1]
        node = self

        class Client:
            def service_is_ready(self) -> bool:
                return name in node.reachable

            def call_async(self, _request: Any) -> FakeFuture:
                node.asked.append(name)
                return FakeFuture(SimpleNamespace(success=True))

        return Client()


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(lifecycle, "LINK_WAIT_S", 0.05)
    monkeypatch.setattr(lifecycle, "TRANSITION_TIMEOUT_S", 0.4)


def test_a_node_never_seen_is_renewed_and_then_configured(quick):
    node, renewed = FakeNode(reachable={"scour_locator"}), []

    def renew(name: str) -> None:  # the new participant's link completes
        renewed.append(name)
        node.reachable.add(name)

    driver = lifecycle.LifecycleDriver(node, lambda _s: None)
    alive = {"scour_locator": lambda: True, "scour_sensor_S1": lambda: True}
    assert driver.configure_all(alive, renew) == {}
    assert renewed == ["scour_sensor_S1"]
    assert sorted(node.asked) == ["scour_locator", "scour_sensor_S1"]


def test_a_node_still_unseen_after_its_renewals_fails_with_why(quick):
    node, renewed = FakeNode(), []
    driver = lifecycle.LifecycleDriver(node, lambda _s: None)
    failed = driver.configure_all({"scour_sensor_S1": lambda: True}, renewed.append)
    assert renewed == ["scour_sensor_S1"] * lifecycle.RENEWALS
    assert failed["scour_sensor_S1"].startswith("scour_sensor_S1: its lifecycle services never appeared")
    assert f"started {lifecycle.RENEWALS + 1} times" in failed["scour_sensor_S1"]


def test_without_renew_a_node_unseen_fails_once_started(quick):
    driver = lifecycle.LifecycleDriver(FakeNode(), lambda _s: None)
    failed = driver.configure_all({"scour_axle": lambda: True})
    assert "started once" in failed["scour_axle"]


def test_a_dead_node_is_not_renewed(quick):
    renewed: list[str] = []
    driver = lifecycle.LifecycleDriver(FakeNode(), lambda _s: None)
    failed = driver.configure_all({"scour_sim": lambda: False}, renewed.append)
    assert renewed == [] and failed == {"scour_sim": "scour_sim exited before it was configured"}
