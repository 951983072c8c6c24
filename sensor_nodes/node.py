"""scour-sensor: one accelerometer. Adds seeded noise at the set SNR, republishes, and detects from
its own (noisy) signal that the vehicle has left the bridge. Never reads ground truth."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor

from msgs_schema import contract
from msgs_schema.node_base import ScourNode
from msgs_schema.runtime import seconds_to_stamp, spin_node, stamp_to_seconds
from scour_sim_node.config import SimulationConfig
from sensor_nodes.departure import DepartureDetector
from sensor_nodes.noise import NoiseSource, noise_sigma, reference_power


class SensorNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_sensor")
        d = self.declare_parameter
        d("sensor_id", "S1", ParameterDescriptor(description="S1..S4"))
        d(
            "snr",
            10.0,
            ParameterDescriptor(description="power SNR against the reference pass (sensor_nodes.noise)"),
        )
        d("seed", 0, ParameterDescriptor(description="seed of this sensor's noise"))
        d(
            "reference_dt",
            0.001,
            ParameterDescriptor(description="dt of the reference pass that calibrates the SNR"),
        )
        p = self.get_parameter
        self.sensor_id = str(p("sensor_id").value)
        if self.sensor_id not in contract.SENSORS:
            raise ValueError(f"sensor_id = {self.sensor_id!r}: must be one of {contract.SENSORS}")
        snr = float(p("snr").value)
        power = reference_power(SimulationConfig(dt=float(p("reference_dt").value)))[self.sensor_id]
        self.sigma = noise_sigma(snr, power)
        self.noise = NoiseSource(self.sigma, int(p("seed").value))

        from scour_msgs.msg import AccelBlock, Departure

        self._Departure = Departure
        q = contract.qos_profile
        t_in, t_out, t_dep = (
            contract.raw(self.sensor_id),
            contract.sensor(self.sensor_id),
            contract.departure(self.sensor_id),
        )
        self.pub = self.create_publisher(AccelBlock, t_out.name, q(t_out.qos))
        self.dep_pub = self.create_publisher(Departure, t_dep.name, q(t_dep.qos))
        self.sub = self.create_subscription(AccelBlock, t_in.name, self.on_block, q(t_in.qos))
        self.detectors: dict[int, DepartureDetector] = {}
        self.departures = 0
        self.problems: list[str] = []
        self.create_timer(1.0, self.on_timer)
        self.get_logger().info(f"{self.sensor_id}: SNR {snr:g} → noise σ {self.sigma:.3e} m/s²")

    def on_block(self, msg: Any) -> None:
        self.received[self.sub.topic_name] += 1
        noisy = self.noise.add(np.asarray(msg.accel, dtype=np.float64))
        msg.accel = noisy
        det = self.detectors.get(msg.pass_id)
        if det is None:
            det = self.detectors[msg.pass_id] = DepartureDetector(msg.sample_rate_hz)
            for old in [k for k in self.detectors if k < msg.pass_id - 1]:
                del self.detectors[old]
        event = None
        try:
            event = det.feed(noisy, int(msg.first_index))
        except ValueError as exc:  # gap or bad samples: this pass's detection is abandoned, said once
            self.problems.append(f"pass {msg.pass_id}: {exc}")
            self.get_logger().warning(f"pass {msg.pass_id}: departure detection stopped: {exc}")
            self.detectors[msg.pass_id] = _Dead()  # type: ignore[assignment]
        found = getattr(self.detectors[msg.pass_id], "event", None)
        if found is not None:
            msg.departure_index = int(found.sample_index)
            msg.departure_detected_at = int(found.detected_at_index)
        self.publish(self.pub, msg)
        if event is None:
            return
        dep = self._Departure()
        t0 = stamp_to_seconds(msg.header.stamp) - int(msg.first_index) / msg.sample_rate_hz
        dep.header.stamp = seconds_to_stamp(t0 + event.sample_index / msg.sample_rate_hz)
        dep.header.frame_id = self.sensor_id
        dep.sensor_id = self.sensor_id
        dep.pass_id = msg.pass_id
        dep.departure_time_s = event.sample_index / msg.sample_rate_hz
        dep.sample_index = event.sample_index
        dep.detected_at_index = event.detected_at_index
        dep.confidence = event.confidence
        self.publish(self.dep_pub, dep)
        self.departures += 1
        self.get_logger().info(
            f"pass {msg.pass_id}: departure at {dep.departure_time_s:.3f} s "
            f"(confidence {event.confidence:.2f})"
        )

    def on_timer(self) -> None:
        values = {"sensor": self.sensor_id, "departures": self.departures, "noise_sigma": self.sigma}
        values["blocks"] = self.received[self.sub.topic_name]
        self.publish_diagnostics(
            1 if self.problems else 0, self.problems[-1] if self.problems else "ok", values
        )


class _Dead:
    """A detector that has given up on its pass."""

    def feed(self, samples: Any, first_index: int) -> None:
        return None


def main(args: Any = None) -> int:
    return spin_node(SensorNode, args)


if __name__ == "__main__":
    sys.exit(main())
