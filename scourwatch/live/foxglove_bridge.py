"""scour-foxglove: the graph's topics, live, in Foxglove (its WebSocket protocol, ``foxglove-sdk``).

Every recorded topic of the contract is taken as serialised CDR (no decoding) and logged on a
Foxglove channel of the same name with its ``ros2msg`` schema — the message definitions the bags
carry — so Foxglove decodes alerts, modal estimates, diagnostics and the sensor blocks itself.
Foxglove has no spectrum panel, so the bridge also logs each sensor's amplitude spectrum of its
last ``SPECTRUM_S`` seconds, once a second, on ``/foxglove/spectrum/Sx`` (JSON: frequency_hz,
amplitude). Loopback (127.0.0.1:8765) unless told otherwise. Open Foxglove, "Open connection",
Foxglove WebSocket, ``ws://127.0.0.1:8765``, and import ``docs/foxglove_layout.json``.
"""

from __future__ import annotations

import signal

signal.signal(signal.SIGINT, signal.SIG_DFL)  # quiet Ctrl-C during the imports (see the node modules)

import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bridge_model.bridge_file import sensor_names
from msgs_schema import contract, params
from scour_ros.node_base import ScourNode
from scour_ros.runtime import qos_profile, spin_node
from scourwatch.bag.schema import full_definition
from scourwatch.live.spectrum import amplitude_spectrum

SPECTRUM_S = 8.0
"""Length of signal each live spectrum is taken over, s."""
SPECTRUM_SCHEMA = {
    "type": "object",
    "properties": {
        "sensor_id": {"type": "string"},
        "frequency_hz": {"type": "array", "items": {"type": "number"}},
        "amplitude": {"type": "array", "items": {"type": "number"}},
    },
}


def bridged_topics(sensors: tuple[str, ...] = contract.SENSORS) -> list[contract.Topic]:
    """What Foxglove is offered: every topic the recorder keeps (not the flow control traffic)."""
    return [t for t in contract.all_topics(sensors) if t.recorded]


class FoxgloveBridge(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_foxglove")

    def configure(self) -> None:
        """Lifecycle configure: parameters read and checked, publishers and subscriptions opened."""
        v = params.declare(self, "scour_foxglove")
        import foxglove

        self.sensors = sensor_names(v["bridge_file"])
        self.latched: dict[str, list[bytes]] = {
            t.name: [] for t in bridged_topics(self.sensors) if t.qos.durability == "transient_local"
        }
        """The last messages of each transient-local topic (alerts, departures, truth, diagnostics):
        Foxglove channels do not latch, so the first client to subscribe gets them again."""
        self.subscribers: dict[str, int] = {}
        bridge = self

        class Latch(foxglove.ServerListener):  # type: ignore[misc]
            def on_subscribe(self, client: Any, channel: Any) -> None:
                bridge.subscribers[channel.topic] = bridge.subscribers.get(channel.topic, 0) + 1
                if bridge.subscribers[channel.topic] == 1:
                    for data in list(bridge.latched.get(channel.topic, [])):
                        bridge.channels[channel.topic].log(data, log_time=time.time_ns())

            def on_unsubscribe(self, client: Any, channel: Any) -> None:
                bridge.subscribers[channel.topic] = max(0, bridge.subscribers.get(channel.topic, 0) - 1)

        self.server = foxglove.start_server(
            name="scourwatch", host=v["host"], port=v["port"], server_listener=Latch()
        )
        self.channels: dict[str, Any] = {}
        self.forwarded = 0
        for t in bridged_topics(self.sensors):
            schema = foxglove.Schema(name=t.type, encoding="ros2msg", data=full_definition(t.type).encode())
            self.channels[t.name] = foxglove.Channel(t.name, schema=schema, message_encoding="cdr")
            self.create_subscription(
                contract.message_type(t.type), t.name, self._forwarder(t.name), qos_profile(t.qos), raw=True
            )
        from rclpy.serialization import deserialize_message

        self._deserialize = deserialize_message
        self._AccelBlock = contract.message_type(contract.sensor("S1").type)
        self.recent: dict[str, list[NDArray[np.float64]]] = {s: [] for s in self.sensors}
        self.fs: dict[str, float] = {}
        self.spectra = {
            s: foxglove.Channel(f"/foxglove/spectrum/{s}", schema=SPECTRUM_SCHEMA) for s in self.sensors
        }
        self.create_timer(1.0, self._log_spectra)
        self.get_logger().info(
            f"Foxglove WebSocket on ws://{v['host']}:{self.server.port}: {len(self.channels)} topics"
            f" and {len(self.spectra)} live spectra"
        )

    def _forwarder(self, topic: str) -> Callable[[bytes], None]:
        channel = self.channels[topic]
        sensor = next((s for s in self.sensors if topic == contract.sensor(s).name), None)

        latched = self.latched.get(topic)

        def forward(data: bytes) -> None:
            if latched is not None:
                latched.append(bytes(data))
                del latched[:-100]
            channel.log(data, log_time=time.time_ns())
            self.forwarded += 1
            if sensor is not None:
                self._keep(sensor, data)

        return forward

    def _keep(self, sensor: str, data: bytes) -> None:
        """The noisy signal's last SPECTRUM_S seconds, for the live spectrum."""
        msg = self._deserialize(data, self._AccelBlock)
        self.fs[sensor] = float(msg.sample_rate_hz)
        blocks = self.recent[sensor]
        blocks.append(np.asarray(msg.accel, dtype=float))
        keep = int(SPECTRUM_S * self.fs[sensor])
        while sum(b.size for b in blocks) - blocks[0].size >= keep:
            blocks.pop(0)

    def _log_spectra(self) -> None:
        for s, blocks in self.recent.items():
            if blocks and s in self.fs:
                f, a = amplitude_spectrum(np.concatenate(blocks), self.fs[s])
                if f:
                    self.spectra[s].log({"sensor_id": s, "frequency_hz": f, "amplitude": a})

    def goodbye(self) -> None:
        self.get_logger().info(f"{self.forwarded} messages forwarded to Foxglove")
        super().goodbye()
        self.server.stop()


def main(args: Any = None) -> int:
    argv = None if args is None else [sys.argv[0], *args]
    return spin_node(FoxgloveBridge, argv, kind="scour_foxglove")


if __name__ == "__main__":
    sys.exit(main())
