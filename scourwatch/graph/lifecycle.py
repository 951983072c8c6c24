"""The launcher's side of the managed life cycle: every node started with ``autostart:=false`` is
configured and activated over its ``lifecycle_msgs`` services. All are configured at once (each
as soon as its services appear: their set-up overlaps), then activated one by one, consumers
before producers (the recorder first, then live views, the locator, the sensors, the axle
detector, and last the simulator or the replay), so that nobody talks before its listeners are up."""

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

    def __init__(self, node: Any, spin: Callable[[float], None]) -> None:
        """``spin(seconds)``: let ``node`` handle what has arrived (the monitor's)."""
        self.node = node
        self._spin = spin
        self._clients: dict[str, Any] = {}

    def _client(self, name: str) -> Any:
        from lifecycle_msgs.srv import ChangeState

        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(ChangeState, f"/{name}/change_state")
        return client

    @staticmethod
    def _request(transition: str) -> Any:
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        request = ChangeState.Request()
        request.transition.id = getattr(Transition, f"TRANSITION_{transition.upper()}")
        return request

    def configure_all(self, alive: dict[str, Callable[[], bool]]) -> dict[str, str]:
        """Configure every node of ``alive`` (name → is its process running) at once; the ones
        that did not configure, with why (a node that died, refused, or never answered)."""
        futures: dict[str, Any] = {}
        failed: dict[str, str] = {}
        pending = set(alive)
        deadline = time.monotonic() + TRANSITION_TIMEOUT_S
        while pending:
            for name in sorted(pending):
                future = futures.get(name)
                if not alive[name]():
                    failed[name] = f"{name} exited before it was configured"
                elif future is None and self._client(name).service_is_ready():
                    futures[name] = self._client(name).call_async(self._request("configure"))
                    continue
                elif future is None or not future.done():
                    if time.monotonic() < deadline:
                        continue
                    failed[name] = f"{name}: not configured within {TRANSITION_TIMEOUT_S:g} s"
                elif not future.result().success:
                    failed[name] = f"{name}: configure refused"
                pending.discard(name)
            self._spin(0.02)
        return failed

    def change(self, name: str, transition: str, alive: Callable[[], bool]) -> str | None:
        """``transition`` ("configure", "activate", "deactivate", "shutdown") of node ``name``;
        None when done, else why not (the node died, refused, or never answered)."""
        client = self._client(name)
        deadline = time.monotonic() + TRANSITION_TIMEOUT_S
        while not client.service_is_ready():
            if not alive():
                return f"{name} exited before its {transition}"
            if time.monotonic() > deadline:
                return f"{name}: no lifecycle service after {TRANSITION_TIMEOUT_S:g} s"
            self._spin(0.05)
        future = client.call_async(self._request(transition))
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
