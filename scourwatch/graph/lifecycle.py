"""The launcher's side of the managed life cycle: every node started with ``autostart:=false`` is
configured and activated over its ``lifecycle_msgs`` services, consumers before producers (the
recorder first, then live views, the locator, the sensors, the axle detector, and last the
simulator or the replay), so that nobody talks before its listeners are up."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

BRING_UP_ORDER = ("scour_record", "scour_foxglove", "scour_locator", "scour_sensor_", "scour_axle")
"""Consumers first; whatever is not listed (the producers) comes last."""
TRANSITION_TIMEOUT_S = 120.0
"""A node's services may take this long to appear (imports, the numba cache, an FE model)."""


def order(names: Iterable[str]) -> list[str]:
    """``names`` in bring-up order (stable within a rank)."""

    def rank(name: str) -> int:
        return next((k for k, p in enumerate(BRING_UP_ORDER) if name.startswith(p)), len(BRING_UP_ORDER))

    return sorted(names, key=rank)


class LifecycleDriver:
    """Calls nodes' ``change_state`` services from the launcher's own node."""

    def __init__(self, node: Any) -> None:
        self.node = node
        self._clients: dict[str, Any] = {}

    def change(self, name: str, transition: str, alive: Callable[[], bool]) -> str | None:
        """``transition`` ("configure", "activate", "deactivate", "shutdown") of node ``name``;
        None when done, else why not (the node died, refused, or never answered)."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(ChangeState, f"/{name}/change_state")
        deadline = time.monotonic() + TRANSITION_TIMEOUT_S
        while not client.service_is_ready():
            if not alive():
                return f"{name} exited before its {transition}"
            if time.monotonic() > deadline:
                return f"{name}: no lifecycle service after {TRANSITION_TIMEOUT_S:g} s"
            self._spin(0.05)
        request = ChangeState.Request()
        request.transition.id = getattr(Transition, f"TRANSITION_{transition.upper()}")
        future = client.call_async(request)
        while not future.done():
            if not alive():
                return f"{name} exited during its {transition}"
            if time.monotonic() > deadline:
                return f"{name}: its {transition} did not answer within {TRANSITION_TIMEOUT_S:g} s"
            self._spin(0.05)
        return None if future.result().success else f"{name}: {transition} refused"

    def bring_up(self, name: str, alive: Callable[[], bool]) -> str | None:
        """Configure, then activate ``name``."""
        return self.change(name, "configure", alive) or self.change(name, "activate", alive)

    def _spin(self, seconds: float) -> None:
        import rclpy

        rclpy.spin_once(self.node, timeout_sec=seconds)
