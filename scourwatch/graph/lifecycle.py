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
ASK_AGAIN_S = 2.0
"""A transition not answered for this long: ask the node's state (and again, as long as needed)."""
TRANSITION_TIMEOUT_S = 120.0
"""A node's services may take this long to appear (imports, the numba cache, an FE model)."""
LINK_WAIT_S = 45.0
"""A node alive this long whose services were never seen: its link to the launcher is renewed."""
RENEWALS = 2
"""At most this many renewals of one node before its bring-up fails."""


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
        self._state_clients: dict[str, Any] = {}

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

    def _state(self, name: str) -> Any:
        """A GetState request to ``name`` (its future): asked again whenever an answer is late."""
        from lifecycle_msgs.srv import GetState

        client = self._state_clients.get(name)
        if client is None:
            client = self._state_clients[name] = self.node.create_client(GetState, f"/{name}/get_state")
        return client.call_async(GetState.Request()) if client.service_is_ready() else None

    def _reached(self, name: str, transition: str, asked: dict[str, Any]) -> bool:
        """Whether ``name`` is already where ``transition`` leads. A service response can be lost
        (rmw_fastrtps: "failed to send response (timeout)" when the client's reader has not matched
        yet: a startup run waited 120 s for a configure the locator had done), so a late answer is
        checked by asking the node's state, again every ASK_AGAIN_S, until one comes back."""
        from lifecycle_msgs.msg import State

        target = {"configure": State.PRIMARY_STATE_INACTIVE, "activate": State.PRIMARY_STATE_ACTIVE}.get(
            transition
        )
        if target is None:
            return False
        future, since = asked.get(name, (None, 0.0))
        if future is not None and future.done():
            if future.result() is not None and future.result().current_state.id == target:
                return True
            future = None
        if future is None and time.monotonic() - since >= ASK_AGAIN_S:
            asked[name] = (self._state(name), time.monotonic())
        return False

    def configure_all(
        self, alive: dict[str, Callable[[], bool]], renew: Callable[[str], None] | None = None
    ) -> dict[str, str]:
        """Configure every node of ``alive`` (name → is its process running) at once; the ones
        that did not configure, with why (a node that died, refused, or never answered).

        A node whose services the launcher has not seen ``LINK_WAIT_S`` after its start, its
        process alive, is renewed by ``renew`` (stopped and started again, still managed) up to
        ``RENEWALS`` times: under ``--secure`` a TLS link between two participants sometimes never
        completes (Fast DDS 2.14 TCP: in 4 of 20 starts on one host, the launcher's link to the sim or a
        sensor), and a new participant on a new port opens new links (``placement.renew_profile``)."""
        futures: dict[str, Any] = {}
        failed: dict[str, str] = {}
        asked: dict[str, Any] = {}
        since = dict.fromkeys(alive, time.monotonic())
        renewals = dict.fromkeys(alive, 0)
        pending = set(alive)
        while pending:
            for name in sorted(pending):
                future, waited = futures.get(name), time.monotonic() - since[name]
                if not alive[name]():
                    failed[name] = f"{name} exited before it was configured"
                elif future is None and self._client(name).service_is_ready():
                    futures[name] = self._client(name).call_async(self._request("configure"))
                    continue
                elif future is None:
                    why = self._unseen(name, waited, renew, renewals, since)
                    if why is None:
                        continue
                    failed[name] = why
                elif not future.done():
                    if self._reached(name, "configure", asked):
                        pending.discard(name)
                        continue
                    if waited < TRANSITION_TIMEOUT_S:
                        continue
                    failed[name] = f"{name}: not configured within {TRANSITION_TIMEOUT_S:g} s"
                elif not future.result().success:
                    failed[name] = f"{name}: configure refused"
                pending.discard(name)
            self._spin(0.02)
        return failed

    @staticmethod
    def _unseen(
        name: str, waited: float, renew: Callable[[str], None] | None, renewals: dict[str, int],
        since: dict[str, float],
    ) -> str | None:  # fmt: skip
        """A node whose services have not appeared after ``waited`` s: renewed when due (None),
        still in time (None), or why it failed."""
        if renew is not None and waited >= LINK_WAIT_S and renewals[name] < RENEWALS:
            renewals[name] += 1
            renew(name)
            since[name] = time.monotonic()
            return None
        if waited < TRANSITION_TIMEOUT_S:
            return None
        starts = "started once" if renewals[name] == 0 else f"started {renewals[name] + 1} times"
        return f"{name}: its lifecycle services never appeared ({waited:.0f} s, {starts})"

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
        asked: dict[str, Any] = {}
        while not future.done():
            if self._reached(name, transition, asked):
                return None
            if not alive():
                return f"{name} exited during its {transition}"
            if time.monotonic() > deadline:
                return f"{name}: its {transition} did not answer within {TRANSITION_TIMEOUT_S:g} s"
            self._spin(0.05)
        return None if future.result().success else f"{name}: {transition} refused"
