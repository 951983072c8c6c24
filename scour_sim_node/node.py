"""scour-sim: plays a scenario's passes through the VBI core and publishes the raw sensor blocks.

Thin: parameters and messages only; the physics is scour_sim_node.vbi. Publishing is paced to at
most ``realtime_factor`` × real time and starts only once every raw, sensor and departure topic has
its subscribers, so nothing is lost to a late joiner.
"""

from __future__ import annotations

import signal

# A Ctrl-C (or the launcher's SIGINT) that lands while the heavy imports below are still running
# ends the process quietly instead of printing an import traceback; spin_node installs the
# node's own handlers once it is up.
signal.signal(signal.SIGINT, signal.SIG_DFL)

import sys
import time
from typing import Any

import numpy as np

from bridge_model.config import BridgeConfig, ConfigError, depth_of
from msgs_schema import contract, params
from scour_ros.flow import FlowGate, read_report
from scour_ros.node_base import ScourNode
from scour_ros.runtime import GraphIncomplete, qos_profile, rclpy_spin_once, seconds_to_stamp, spin_node
from scour_sim_node.config import SimulationConfig
from scour_sim_node.site import site_readings
from scour_sim_node.vbi import Pass
from scour_sim_node.world import World

DAY_S = 86_400.0
STREAM_APPROACH_M = 20.0
"""A stream's vehicle joins this far before the deck, at rest on the road (as the traffic study)."""
TAIL_S = 1.0
"""Extra free vibration simulated after the scenario's free_vibration_s, so a 32 s window that
starts at a (slightly late) detected departure still fits inside the pass."""


class ScourSimNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_sim")

    def configure(self) -> None:
        """Lifecycle configure: parameters read and checked, publishers and subscriptions opened."""
        v = params.declare(self, "scour_sim")
        path = v["scenario_file"]
        if not path:
            raise ValueError("parameter scenario_file is required")
        self.scenario = World.from_yaml(path)
        if v["bridge_config"] and self.scenario.design is not None:
            raise ConfigError("bridge_config: the scenario names a bridge file; give one or the other")
        design = BridgeConfig.from_yaml(v["bridge_config"]) if v["bridge_config"] else None
        self.bridge = self.scenario.bridge(design)
        self.block_size = v["block_size"]
        self.rtf = v["realtime_factor"]
        self.wait_s = v["wait_for_subscribers_s"]
        self.n_raw = v["subscribers_per_raw_topic"]
        self.n_sub = v["subscribers_per_sensor_topic"]
        base = self.scenario.simulation
        self.sim = SimulationConfig(
            dt=base.dt, free_vibration_s=base.free_vibration_s + TAIL_S, sensors=self.scenario.sensors
        )
        self.sensors = [s.name for s in self.sim.sensors]

        from rosgraph_msgs.msg import Clock
        from scour_msgs.msg import AccelBlock, BridgeTruth, PassTruth

        self._Clock, self._AccelBlock, self._PassTruth = Clock, AccelBlock, PassTruth
        q = qos_profile
        self.raw_pub = {
            s: self.create_publisher(AccelBlock, contract.raw(s).name, q(contract.raw(s).qos))
            for s in self.sensors
        }
        self.clock_pub = self.create_publisher(Clock, contract.CLOCK_TOPIC.name, q(contract.CLOCK_TOPIC.qos))
        self.truth_pub = self.create_publisher(PassTruth, contract.TRUTH.name, q(contract.TRUTH.qos))
        self.bridge_truth_pub = self.create_publisher(
            BridgeTruth, contract.BRIDGE_TRUTH.name, q(contract.BRIDGE_TRUTH.qos)
        )
        self._BridgeTruth = BridgeTruth
        t = contract.VEHICLE_TRUTH
        self.vehicle_truth_pub = self.create_publisher(PassTruth, t.name, q(t.qos))
        self.axle_pub = None
        if v["axle_strips"]:
            from scour_msgs.msg import AxleCrossing

            self._AxleCrossing = AxleCrossing
            t = contract.AXLE_CROSSINGS
            self.axle_pub = self.create_publisher(AxleCrossing, t.name, q(t.qos))
        self.site = self.scenario.site
        self.temperature_pub: dict[str, Any] = {}
        if self.site is not None:
            from sensor_msgs.msg import Temperature

            self._Temperature = Temperature
            for name in contract.THERMOMETERS:
                t = contract.temperature(name)
                self.temperature_pub[name] = self.create_publisher(Temperature, t.name, q(t.qos))
            self.readings = site_readings(self.site)
            self.next_reading = 0
        self.gate = FlowGate(max_lag_blocks=v["max_lag_blocks"])
        self.create_subscription(
            contract.message_type(contract.FLOW.type), contract.FLOW.name, self._on_flow, q(contract.FLOW.qos)
        )
        self.flow_waits_s = 0.0
        """Wall time spent waiting for the slowest consumer (back-pressure)."""
        self.get_logger().info(
            f"scenario {path}: {len(self.scenario.passes)} passes, dt {self.sim.dt} s, "
            f"blocks of {self.block_size}"
        )

    def _wait_for_graph(self) -> None:
        need = [(contract.raw(s).name, self.n_raw) for s in self.sensors]
        need += [(contract.sensor(s).name, self.n_sub) for s in self.sensors]
        events = contract.episodes if self.scenario.traffic is not None else contract.departure
        need += [(events(s).name, self.n_sub) for s in self.sensors]
        if self.axle_pub is not None:
            need.append((contract.AXLE_CROSSINGS.name, self.n_raw))
        need += [(contract.temperature(t).name, self.n_sub) for t in self.temperature_pub]
        t0 = time.monotonic()
        while True:
            missing = [t for t, n in need if self.graph_readers(t) < n]
            if not missing:
                break
            if time.monotonic() - t0 > self.wait_s:
                raise GraphIncomplete(f"too few subscribers on {missing[0]} after {self.wait_s:g} s")
            time.sleep(0.05)
        left = max(0.0, self.wait_s - (time.monotonic() - t0))
        waiting = self.wait_until_consumers_ready(
            {contract.raw(s).name: self.raw_pub[s] for s in self.sensors},
            lambda: {node for node, _ in self.gate.lives},
            left,
            {contract.raw(s).name: self.n_raw for s in self.sensors},
        )
        if waiting:
            self.get_logger().warning(f"starting without {', '.join(waiting)} ready after {self.wait_s:g} s")

    def _on_flow(self, msg: Any) -> None:
        for node, life, taken in read_report(msg):
            self.gate.report(node, life, taken, self._published_raw())

    def _published_raw(self) -> dict[str, int]:
        return {contract.raw(s).name: self.published[contract.raw(s).name] for s in self.sensors}

    def _wait_for_consumers(self) -> None:
        """Back-pressure: hold the next block while a live consumer is too far behind."""
        rclpy_spin_once(self, 0.0)
        if not self.gate.must_wait(self._published_raw()):
            return
        t0 = time.monotonic()
        while self.gate.must_wait(self._published_raw()):
            rclpy_spin_once(self, 0.005)
        self.flow_waits_s += time.monotonic() - t0

    def _truth(self, pass_id: int, p: Pass, t_offset: float) -> Any:
        spec = p.spec
        truth = self._PassTruth()
        truth.header.stamp = seconds_to_stamp(t_offset)
        truth.pass_id = pass_id
        truth.speed_kmh, truth.road_class, truth.seed = spec.speed_kmh, spec.road_class, spec.seed
        # The message's three fields are the paper's supports (any other bridge's: 0, its own
        # supports are in the scenario).
        truth.scour_lhs_m, truth.scour_pier_m, truth.scour_rhs_m = (
            depth_of(spec.scour, s) for s in ("lhs", "pier", "rhs")
        )
        truth.front_enters_s = p.times["front_enters_s"]
        truth.rear_leaves_s = p.departure_time
        truth.n_samples = p.n_samples
        truth.sample_rate_hz = 1.0 / self.sim.dt
        return truth

    def _publish_crossing(self, pass_id: int, t_offset: float, end: int, axle: int, time_s: float) -> None:
        msg = self._AxleCrossing()
        msg.header.stamp = seconds_to_stamp(t_offset + time_s)
        msg.header.frame_id = "deck_entry" if end == contract.AXLE_ENTRY else "deck_exit"
        msg.pass_id, msg.end, msg.axle, msg.time_s = pass_id, end, axle, time_s
        self.publish(self.axle_pub, msg)

    def _publish_readings(self, until_s: float) -> None:
        """Every thermometer reading stamped at or before ``until_s`` (sim time) not yet published."""
        t, values = self.readings
        variance = self.site.thermometers.variance_c2  # type: ignore[union-attr]
        while self.next_reading < t.size and t[self.next_reading] <= until_s:
            k = self.next_reading
            stamp = seconds_to_stamp(float(t[k]))
            for name, pub in self.temperature_pub.items():
                msg = self._Temperature()
                msg.header.stamp = stamp
                msg.header.frame_id = name
                msg.temperature = float(values[name][k])
                msg.variance = variance
                self.publish(pub, msg)
            self.next_reading += 1

    def run(self) -> int:
        if self.scenario.traffic is not None:
            return self._run_stream()
        return self._run_passes()

    def _run_stream(self) -> int:
        """A traffic scenario: one continuous stream (pass_id STREAM_PASS_ID, sample indices from
        0 to its end), no pass boundaries on any topic a sensor or the locator reads; every
        vehicle's truth on /bridge/truth/vehicles as it leaves the deck."""
        import dataclasses

        from scour_sim_node.road import generate_profile
        from scour_sim_node.stream import Stream
        from scour_sim_node.traffic import vehicles

        traffic = self.scenario.traffic
        assert traffic is not None
        sim = dataclasses.replace(self.sim, approach_m=STREAM_APPROACH_M)
        fleet = vehicles(traffic)
        rng = np.random.default_rng([traffic.seed, 8])
        road = generate_profile(traffic.road_class, -3 * STREAM_APPROACH_M, 200.0, rng)
        stream = Stream(fleet, traffic.duration_s, road, bridge=self.bridge, sim=sim,
                        scour_schedule=traffic.scour_schedule)  # fmt: skip
        truth = stream.truth()
        effective = [(step * sim.dt, c.scour) for step, c in stream.changes]
        leaving = sorted(range(len(truth)), key=lambda i: float(truth[i]["leaves_s"]))
        self.get_logger().info(
            f"traffic stream: {traffic.duration_s:g} s, {len(fleet)} vehicles "
            f"({', '.join(f'{k} {sum(v.model.name == k for v in fleet)}' for k, _ in traffic.mix)}), "
            f"{len(effective)} scour change(s)"
        )
        self._wait_for_graph()
        time.sleep(0.3)
        wall0 = time.monotonic()
        self._publish_bridge_truth()
        next_status = 0.0
        fs = 1.0 / sim.dt
        for block in stream.blocks(self.block_size):
            self._wait_for_consumers()
            t_first = float(block.t[0])
            stamp = seconds_to_stamp(t_first)
            self._publish_raw(contract.STREAM_PASS_ID, block, stamp)
            t_end = t_first + len(block.t) * sim.dt
            while leaving and float(truth[leaving[0]]["leaves_s"]) < t_end:
                i = leaving.pop(0)
                self.publish(self.vehicle_truth_pub, self._vehicle_truth(i, truth[i], effective, fs))
            self._publish_clock_and_pace(stamp, t_end, wall0)
            if t_end >= next_status:
                next_status = t_end + 10.0
                blocks = sum(self.published[contract.raw(s).name] for s in self.sensors)
                self.publish_diagnostics(0, "ok", {
                    "stream_s": f"{t_end:.1f}",
                    "duration_s": f"{traffic.duration_s:g}",
                    "vehicles_done": len(truth) - len(leaving),
                    "vehicles": len(truth),
                    "blocks": blocks,
                    "blocks_per_s": f"{self.rate('blocks', blocks):.1f}",
                    "waited_for_consumers_s": f"{self.flow_waits_s:.2f}",
                })  # fmt: skip
        blocks = sum(self.published[contract.raw(s).name] for s in self.sensors)
        self.get_logger().info(
            f"stream done: {blocks} blocks, {len(truth) - len(leaving)} vehicles, "
            f"{stream.unconverged_steps} unconverged VBI steps"
        )
        if not self.wait_for_delivery(
            [*self.raw_pub.values(), self.clock_pub, self.vehicle_truth_pub, self.bridge_truth_pub]
        ):
            self.get_logger().warning("some subscribers did not acknowledge every block within 30 s")
        return 0

    def _publish_bridge_truth(self) -> None:
        """The world's bridge factors (latched): for tests and studies, never read by the locator."""
        truth = self._BridgeTruth()
        f = self.bridge.factors
        truth.soil_stiffness_factor, truth.deck_e_factor = f.soil_stiffness_factor, f.deck_E_factor
        truth.substructure_e_factor, truth.mass_factor = f.substructure_E_factor, f.mass_factor
        truth.soil_profile = f.soil_profile
        self.publish(self.bridge_truth_pub, truth)

    def _publish_raw(self, pass_id: int, block: Any, stamp: Any) -> None:
        """One block of every sensor's noiseless accelerations."""
        for j, s in enumerate(self.sensors):
            msg = self._AccelBlock()
            msg.header.stamp = stamp
            msg.header.frame_id = s
            msg.sensor_id = s
            msg.pass_id = pass_id
            msg.first_index = block.start
            msg.sample_rate_hz = 1.0 / self.sim.dt
            msg.accel = np.ascontiguousarray(block.accel[:, j])
            self.publish(self.raw_pub[s], msg)

    def _publish_clock_and_pace(self, stamp: Any, paced_s: float, wall0: float) -> None:
        """/clock at the block's stamp, then hold until ``paced_s`` of sim time is due at
        ``realtime_factor`` (0: no hold)."""
        clock = self._Clock()
        clock.clock = stamp
        self.publish(self.clock_pub, clock)
        if self.rtf > 0:
            ahead = paced_s / self.rtf - (time.monotonic() - wall0)
            if ahead > 0:
                time.sleep(ahead)

    def _vehicle_truth(self, i: int, v: dict[str, Any], effective: list[tuple[float, Any]], fs: float) -> Any:
        msg = self._PassTruth()
        enters = float(v["enters_s"])
        msg.header.stamp = seconds_to_stamp(enters)
        msg.header.frame_id = str(v["vehicle"])
        msg.pass_id = i
        msg.speed_kmh = float(v["speed_m_per_s"]) * 3.6
        traffic = self.scenario.traffic
        assert traffic is not None
        msg.road_class, msg.seed = traffic.road_class, traffic.seed
        scour = next((sc for t, sc in reversed(effective) if t <= enters), None)
        if scour is not None:
            msg.scour_lhs_m, msg.scour_pier_m, msg.scour_rhs_m = scour.lhs, scour.pier, scour.rhs
        msg.front_enters_s = enters
        msg.rear_leaves_s = float(v["leaves_s"])
        msg.n_samples = 0
        msg.sample_rate_hz = fs
        return msg

    def _run_passes(self) -> int:
        self._wait_for_graph()
        time.sleep(0.3)  # let the subscriptions' reliable endpoints finish matching
        t_offset = 0.0
        played_s = 0.0
        """Sim time spent in passes: what ``realtime_factor`` paces (a site's days between passes
        are not waited for)."""
        wall0 = time.monotonic()
        weather = self.site.weather() if self.site is not None else None
        self._publish_bridge_truth()
        for pass_id, spec in enumerate(self.scenario.passes):
            bridge, site_note = self.bridge, ""
            if weather is not None and spec.day is not None:
                if spec.day * DAY_S < t_offset:
                    self.get_logger().warning(
                        f"pass {pass_id}: day {spec.day:g} comes before the previous pass has ended;"
                        f" it starts at {t_offset / DAY_S:.4f} d"
                    )
                t_offset = max(t_offset, spec.day * DAY_S)
                self._publish_readings(t_offset)
                day = t_offset / DAY_S
                bridge = weather.bridge(day, self.bridge)
                frozen = bridge.frozen
                site_note = (
                    f", day {day:.3f}: air {float(weather.at(day, 'air_c')):.1f} °C, core"
                    f" {float(weather.at(day, 'core_c')):.1f} °C (E ×{weather.e_factor(day):.4f})"
                    + (
                        f", frozen {frozen.top_m:.2f}–{frozen.bottom_m:.2f} m"
                        if frozen.bottom_m > frozen.top_m
                        else ""
                    )
                )
            p = Pass(spec, bridge=bridge, sim=self.sim)
            self.publish(self.truth_pub, self._truth(pass_id, p, t_offset))
            self.get_logger().info(
                f"pass {pass_id}: {spec.speed_kmh:g} km/h, road {spec.road_class}, "
                f"scour {spec.scour.as_dict()}{site_note}"
            )
            strips = p.axle_crossings() if self.axle_pub is not None else []
            for block in p.blocks(self.block_size):
                self._wait_for_consumers()
                t_first = t_offset + float(block.t[0])
                stamp = seconds_to_stamp(t_first)
                self._publish_raw(pass_id, block, stamp)
                # An axle crossing goes out with the block in which it happens, as a strip reports.
                t_end = float(block.t[0]) + len(block) * self.sim.dt
                while strips and strips[0][2] < t_end:
                    self._publish_crossing(pass_id, t_offset, *strips.pop(0))
                self._publish_clock_and_pace(
                    stamp, played_s + float(block.t[0]) + len(block) * self.sim.dt, wall0
                )
            t_offset += p.duration_s + self.sim.dt
            played_s += p.duration_s + self.sim.dt
            blocks = sum(self.published[contract.raw(s).name] for s in self.sensors)
            self.publish_diagnostics(
                0,
                "ok",
                {
                    "passes_done": pass_id + 1,
                    "passes": len(self.scenario.passes),
                    "blocks": blocks,
                    "blocks_per_s": f"{self.rate('blocks', blocks):.1f}",
                    "sim_time_s": f"{t_offset:.3f}",
                    "waited_for_consumers_s": f"{self.flow_waits_s:.2f}",
                },
            )
        blocks = sum(self.published[contract.raw(s).name] for s in self.sensors)
        self.get_logger().info(f"scenario done: {blocks} blocks published")
        if not self.wait_for_delivery(
            [*self.raw_pub.values(), self.clock_pub, self.truth_pub, self.bridge_truth_pub]
            + list(self.temperature_pub.values())
            + ([self.axle_pub] if self.axle_pub is not None else [])
        ):
            self.get_logger().warning("some subscribers did not acknowledge every block within 30 s")
        return 0


def main(args: Any = None) -> int:
    argv = None if args is None else [sys.argv[0], *args]
    return spin_node(ScourSimNode, argv, spin=False, kind="scour_sim")


if __name__ == "__main__":
    sys.exit(main())
