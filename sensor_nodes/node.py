"""scour-sensor: one accelerometer. Samples the world at its own clock, adds seeded noise (a density
in µg/√Hz with a 1/f corner, or an SNR), clips and quantises (sensor_nodes.physics), republishes,
and detects from its own output that the vehicle has left the bridge. Never reads ground truth."""

from __future__ import annotations

import signal

# A Ctrl-C (or the launcher's SIGINT) that lands while the heavy imports below are still running
# ends the process quietly instead of printing an import traceback; spin_node installs the
# node's own handlers once it is up.
signal.signal(signal.SIGINT, signal.SIG_DFL)

import copy
import os
import sys
import time
from typing import Any

import numpy as np

from bridge_model.bridge_file import sensor_names
from msgs_schema import contract, identity, params
from msgs_schema.samples import sample_problem
from scour_ros.node_base import ScourNode
from scour_ros.runtime import GraphIncomplete, qos_profile, seconds_to_stamp, spin_node, stamp_to_seconds
from sensor_nodes.axle import AxleCounter, AxleDetectorConfig, Crossing
from sensor_nodes.departure import DepartureDetector
from sensor_nodes.faults import FaultPlan, OutBlock, parse_faults
from sensor_nodes.impulses import ImpulseTracker
from sensor_nodes.imu import ImuPlacer, acceleration_of
from sensor_nodes.noise import REFERENCE_POWER_M2S4, noise_sigma
from sensor_nodes.physics import SENSOR_KEYS, SampleClock, SensorNoise, SensorSpec, digitise


class SensorNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_sensor")

    def configure(self) -> None:
        """Lifecycle configure: parameters read and checked, publishers and subscriptions opened."""
        v = params.declare(self, "scour_sensor")
        self.sensor_id = v["sensor_id"]
        self.recorded = v["input"] in ("recorded", "imu")
        what = self._make_noise(v)
        self.sigma = self.noise.sigma
        self.clocks: dict[int, SampleClock] = {}
        self.faults = parse_faults(v["faults"])
        self.stuck_samples = v["stuck_samples"]
        self.plan: FaultPlan | None = None
        self.need_subscribers = v["subscribers"]
        self.wait_for_subscribers_s = v["wait_for_subscribers_s"]
        self.give_up_unmatched = bool(v["give_up_unmatched"])
        self._held: list[tuple[Any, Any]] | None = [] if self.need_subscribers > 0 else None
        self._started = time.monotonic()

        from scour_msgs.msg import AccelBlock, Departure

        self._Departure = Departure
        q = qos_profile
        t_in, t_out, t_dep = (
            contract.raw(self.sensor_id),
            contract.sensor(self.sensor_id),
            contract.departure(self.sensor_id),
        )
        self.pub = self.create_publisher(AccelBlock, t_out.name, q(t_out.qos))
        self.dep_pub = self.create_publisher(Departure, t_dep.name, q(t_dep.qos))
        self.imu: ImuPlacer | None = None
        if v["input"] == "imu":
            self.sub = self._subscribe_imu(v, AccelBlock)
        else:
            self.sub = self.create_subscription(AccelBlock, t_in.name, self.on_block, q(t_in.qos))
        self.stream = bool(v["stream"])
        self.tracker: ImpulseTracker | None = None
        self.episodes = 0
        if self.stream:
            from scour_msgs.msg import Episodes

            self._Episodes = Episodes
            t_ep = contract.episodes(self.sensor_id)
            self.ep_pub = self.create_publisher(Episodes, t_ep.name, q(t_ep.qos))
        self.host = ""
        if v["host_dir"]:
            self._announce_identity(v["host_dir"])
        self.detectors: dict[int, DepartureDetector] = {}
        self.departures = 0
        self.last_departure = "none"
        self.problems: list[str] = []
        self.problem_count = 0
        self.create_timer(1.0, self.on_timer)
        self._ready_timer = self.create_timer(0.2, self._announce_ready)
        spec = self.spec
        extra = [
            f"1/f below {spec.flicker_corner_hz:g} Hz" if spec.flicker_corner_hz else "",
            f"±{spec.range_g:g} g" if spec.range_g else "",
            f"{spec.adc_bits}-bit" if spec.adc_bits else "",
            f"clock {spec.clock_ppm:+g} ppm" if spec.clock_ppm else "",
            f"{spec.sample_rate_hz:g} Hz",
        ]
        added = "" if self.recorded else f" → white noise σ {self.sigma:.3e} m/s²"
        self.get_logger().info(f"{self.sensor_id}: {what}{added}; " + ", ".join(e for e in extra if e))
        self.on_timer()  # a first status at once (latched): a restarted sensor says so before data flows

    def _make_noise(self, v: dict[str, Any]) -> str:
        """This sensor's accelerometer and noise (by density, else by an SNR against its reference
        pass), after checking it is one of its bridge's sensors; what the noise is, for the log."""
        names = sensor_names(v["bridge_file"])
        if self.sensor_id not in names:
            raise params.ParamError(
                f"scour_sensor.sensor_id = {self.sensor_id!r}: not a sensor of the bridge"
                f" (its sensors: {', '.join(names)})"
            )
        try:
            self.spec = SensorSpec(**{k: v[k] for k in SENSOR_KEYS})
        except ValueError as exc:
            raise params.ParamError(f"scour_sensor.{exc}") from None
        if self.recorded:  # real samples: their own noise, range and ADC are in them already
            added = [k for k in SENSOR_KEYS if k != "sample_rate_hz" and v[k] != getattr(SensorSpec(), k)]
            if added:
                raise params.ParamError(
                    f"scour_sensor.{added[0]}: a recorded input's accelerometer is the real one"
                    " (only sample_rate_hz applies)"
                )
            self.noise = SensorNoise(self.spec, 0, 0.0)
            return "a recording (no noise added)"
        seed = v["seed"] if v["seed"] >= 0 else names.index(self.sensor_id)
        if self.spec.noise_density_ug > 0:
            self.noise = SensorNoise(self.spec, seed)
            what = f"{self.spec.noise_density_ug:g} µg/√Hz"
        else:
            if not v["reference_power"] and self.sensor_id not in REFERENCE_POWER_M2S4:
                raise params.ParamError(
                    f"scour_sensor.snr: {self.sensor_id} has no reference pass to set an SNR against"
                    " (give noise_density_ug, µg/√Hz, or reference_power)"
                )
            power = v["reference_power"] or REFERENCE_POWER_M2S4[self.sensor_id]
            self.noise = SensorNoise(self.spec, seed, noise_sigma(v["snr"], power))
            what = f"SNR {v['snr']:g}"
        return what

    def _subscribe_imu(self, v: dict[str, Any], block_type: Any) -> Any:
        """input:=imu: a driver's sensor_msgs/Imu samples, placed by their stamps (sensor_nodes.imu)
        into the blocks the rest of the chain takes, as if they were a recording's."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from sensor_msgs.msg import Imu

        self._AccelBlock = block_type
        self.axis = v["axis"]
        rate = self.spec.sample_rate_hz
        self.imu = ImuPlacer(rate, max(1, round(0.25 * rate)), v["imu_rate_tolerance"])
        self._imu_said = 0
        self._no_accel = 0
        topic = v["input_topic"] or f"/imu/{self.sensor_id}/data"
        qos = (
            QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
            if v["imu_qos"] == "reliable"
            else QoSProfile(depth=5000, reliability=qos_profile_sensor_data.reliability)
        )
        self.get_logger().info(f"{self.sensor_id}: reading {topic} (sensor_msgs/Imu, axis {self.axis})")
        return self.create_subscription(Imu, topic, self._on_imu, qos)

    def _on_imu(self, msg: Any) -> None:
        assert self.imu is not None
        value = acceleration_of(msg.linear_acceleration, msg.linear_acceleration_covariance, self.axis)
        if value is None:
            self._no_accel += 1
            if self._no_accel in (1, 100, 10000):
                self._problem(
                    f"imu: {self._no_accel} message(s) without acceleration"
                    " (linear_acceleration_covariance[0] = -1: the driver has none): skipped"
                )
            return
        for b in self.imu.feed(stamp_to_seconds(msg.header.stamp), value):
            self._imu_block(b)
        self._say_imu_problems()

    def _imu_block(self, b: Any) -> None:
        block = self._AccelBlock()
        block.header.stamp = seconds_to_stamp(b.stamp_s)
        block.header.frame_id = block.sensor_id = self.sensor_id
        block.pass_id = contract.STREAM_PASS_ID
        block.first_index = b.first_index
        block.sample_rate_hz = self.spec.sample_rate_hz
        block.accel = b.samples
        self.on_block(block)

    def _say_imu_problems(self) -> None:
        assert self.imu is not None
        for text in self.imu.problems[self._imu_said :]:
            self._problem(f"imu: {text}")
        self._imu_said = len(self.imu.problems)

    def _sample(self, msg: Any) -> tuple[int, np.ndarray] | None:
        """The world's block as this sensor samples it: (its first index, its samples, noise,
        range and ADC applied), or None when the block ends before its next sample."""
        pid = int(msg.pass_id)
        clock = self.clocks.get(pid)
        if clock is None:
            clock = self.clocks[pid] = SampleClock(self.spec, msg.sample_rate_hz, int(msg.first_index))
            for old in [k for k in self.clocks if k < pid - 1]:
                del self.clocks[old]
        first = clock.next_index
        y = clock.feed(np.asarray(msg.accel, dtype=np.float64))
        if y.size == 0:
            return None
        return first, digitise(self.spec, y + self.noise.draw(y.size))

    def _readers_matched(self) -> bool:
        """Both outputs matched by the subscribers this sensor waits for (less any live view
        known to the graph: it must not stand in for the locator or the recorder)."""
        for pub in (self.pub, self.ep_pub if self.stream else self.dep_pub):
            known, views = self.graph_subscriptions(pub.topic_name)
            if min(pub.get_subscription_count() - views, known) < self.need_subscribers:
                return False
        return True

    def _announce_identity(self, host_dir: str) -> None:
        """--secure: say which host this is, with its certificate, signed by its key (latched:
        the locator checks it against the CA and the CRL, msgs_schema.identity)."""
        from scour_msgs.msg import HostIdentity

        try:
            cert_pem, key = identity.load_host(host_dir)
        except ValueError as exc:
            raise params.ParamError(f"scour_sensor.{exc}") from None
        msg = HostIdentity()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.node, msg.sensor, msg.certificate_pem = self.get_name(), self.sensor_id, cert_pem
        msg.signature = identity.sign(msg, key)
        self.host = identity.host_of(cert_pem)
        pub = self.create_publisher(HostIdentity, contract.IDENTITY.name, qos_profile(contract.IDENTITY.qos))
        self.publish(pub, msg)
        self.get_logger().info(f"host {self.host}: identity announced on {contract.IDENTITY.name}")

    def _announce_ready(self) -> None:
        """Until the first block: say on /bridge/flow, every 0.2 s, once the outputs are matched
        (the producer waits for it: ``ScourNode.wait_until_consumers_ready``). Repeated, because
        the producer's flow reader may match this writer after the first saying. With
        ``give_up_unmatched`` (the launcher's runs) a sensor still unmatched that long after its
        activation gives up (exit 75): the launcher starts it again, a new participant with new
        links (under ``--secure`` on a port of its own), instead of it publishing into a link that
        never completed (over TLS on one host: once in 20 starts, its link to the recorder or the
        locator)."""
        if self.received[self.sub.topic_name]:
            self._release_held()
            if self._held is None:
                self._ready_timer.cancel()
        elif self._readers_matched():
            self.flow.report(self.received)
        elif self.give_up_unmatched and self.active_since is not None:
            waited = time.monotonic() - self.active_since
            if waited >= self.wait_for_subscribers_s:  # every consumer was active before this node
                raise GraphIncomplete(
                    f"subscribers of {self.pub.topic_name} not all matched"
                    f" {waited:.1f} s after activation (a link that never completed); nothing published"
                )

    def on_block(self, msg: Any) -> None:
        self.took_block(self.sub.topic_name)
        world_first = int(msg.first_index)
        sampled = self._sample(msg)
        if sampled is None:
            return
        first, samples = sampled
        pid = int(msg.pass_id)
        world_stamp = stamp_to_seconds(msg.header.stamp)
        msg.sample_rate_hz = self.spec.sample_rate_hz
        msg.first_index = first
        if self.plan is None:
            self.plan = FaultPlan(self.faults, msg.sample_rate_hz)
        if self.restarts == 0 and self.plan.crash_due(pid, first):  # only in the node's first life
            self.get_logger().error(f"pass {pid}: injected crash at sample {first}")
            self.write_stats()  # the black box: what this life published, for the soak's count
            os._exit(3)  # a hard crash: no goodbye, no acknowledgements (what the launcher must survive)
        noisy = self.plan.samples(pid, first, samples)
        problem = sample_problem(noisy, first, self.stuck_samples)
        if problem:
            self._problem(f"pass {pid}: {problem}")
        if self.stream:
            world_stamp0 = world_stamp - world_first / self.clocks[pid].fw  # the stream's sample 0
            msg.header.stamp = seconds_to_stamp(world_stamp0 + first / msg.sample_rate_hz)
            msg.accel = noisy
            self._send(self.pub, msg)
            self._track(noisy, first, msg.sample_rate_hz, world_stamp0)
            return
        det = self.detectors.get(pid)
        if det is None:
            det = self.detectors[pid] = DepartureDetector(msg.sample_rate_hz)
            for old in [k for k in self.detectors if k < pid - 1]:
                del self.detectors[old]
            if first > 0:  # joined mid-pass (a restart): whether the truck was on is unknown
                self._problem(f"pass {pid}: joined at sample {first}; no departure detection this pass")
                det = self.detectors[pid] = _Dead()  # type: ignore[assignment]
        event = None
        try:
            event = det.feed(noisy, first)
        except ValueError as exc:  # gap or bad samples: this pass's detection is abandoned, said once
            self._problem(f"pass {pid}: departure detection stopped: {exc}")
            self.detectors[pid] = _Dead()  # type: ignore[assignment]
        found = getattr(self.detectors[pid], "event", None)
        missed = bool(self.plan.of(pid, "miss_departure"))
        if found is not None and not missed:
            msg.departure_index = int(found.sample_index)
            msg.departure_detected_at = int(found.detected_at_index)
            for f in self.plan.of(pid, "double_departure"):
                if first >= round(f.at_s * msg.sample_rate_hz) > found.detected_at_index:
                    # a second, later detection in the same pass (what a flaky detector would do)
                    msg.departure_index = round(f.at_s * msg.sample_rate_hz)
                    msg.departure_detected_at = first
        # The sensor stamps its blocks by its own clock, from the pass start it was told.
        stamp = world_stamp - world_first / self.clocks[pid].fw + first / msg.sample_rate_hz
        for out in self.plan.wire(pid, OutBlock(first, noisy)):
            msg.first_index = out.first_index
            msg.accel = out.samples
            msg.header.stamp = seconds_to_stamp(
                stamp + (out.first_index - first) / msg.sample_rate_hz + out.stamp_offset_s
            )
            self._send(self.pub, msg)
        if event is None or missed:
            return
        for _ in range(2 if self.plan.of(pid, "double_departure") else 1):
            self._publish_departure(msg, event, stamp - first / msg.sample_rate_hz)

    def _track(self, noisy: np.ndarray, first: int, rate_hz: float, t0: float) -> None:
        """A stream's loud episodes (``sensor_nodes.impulses``), one Episodes message per block."""
        if self.tracker is None:
            self.tracker = ImpulseTracker(rate_hz)
            self.tracker.restart_at(first)
        if first != self.tracker.next_index:
            self._problem(
                f"stream: samples from {first}, expected {self.tracker.next_index}; episodes restart"
            )
            self.tracker.restart_at(first)
        if not np.all(np.isfinite(noisy)):
            self.tracker.restart_at(first + noisy.size)  # nothing heard in a non-finite block
            found = []
        else:
            found = self.tracker.feed(noisy, first)
        out = self._Episodes()
        out.header.stamp = seconds_to_stamp(t0 + self.tracker.through_index / rate_hz)
        out.header.frame_id = self.sensor_id
        out.sensor_id = self.sensor_id
        out.sample_rate_hz = rate_hz
        out.through_index = self.tracker.through_index
        out.start_index = [e.start_index for e in found]
        out.end_index = [e.end_index for e in found]
        out.date_index = [e.date_index for e in found]
        out.head_peak = [e.head_peak for e in found]
        out.tail_peak = [e.tail_peak for e in found]
        self.episodes += len(found)
        self._send(self.ep_pub, out)

    def _publish_departure(self, msg: Any, event: Any, t0: float) -> None:
        dep = self._Departure()
        dep.header.stamp = seconds_to_stamp(t0 + event.sample_index / msg.sample_rate_hz)
        dep.header.frame_id = self.sensor_id
        dep.sensor_id = self.sensor_id
        dep.pass_id = msg.pass_id
        dep.departure_time_s = event.sample_index / msg.sample_rate_hz
        dep.sample_index = event.sample_index
        dep.detected_at_index = event.detected_at_index
        dep.confidence = event.confidence
        self._send(self.dep_pub, dep)
        self.departures += 1
        self.last_departure = f"pass {msg.pass_id} at {dep.departure_time_s:.3f} s"
        self.get_logger().info(
            f"pass {msg.pass_id}: departure at {dep.departure_time_s:.3f} s "
            f"(confidence {event.confidence:.2f})"
        )

    def _send(self, pub: Any, msg: Any) -> None:
        """Publish, but hold everything until the topic's subscribers (locator, recorder) have
        matched, at most ``wait_for_subscribers_s``: a restarted sensor would otherwise talk into
        the void while discovery catches up (the first life starts only when the sim saw them)."""
        if self._held is not None:
            self._held.append((pub, copy.deepcopy(msg)))  # on_block reuses its message object
            self._release_held()
            return
        self.publish(pub, msg)

    def _release_held(self) -> None:
        """Publish what is held once the readers have matched or the wait is over. Called on every
        block and by a timer: when the last block of a short replay arrived while the readers were
        still unmatched, nothing else would ever release it (the sensor read every block and
        published none)."""
        if not self._held:
            return
        waited = time.monotonic() - self._started
        if not self._readers_matched() and waited < self.wait_for_subscribers_s:
            return
        if waited >= self.wait_for_subscribers_s and not self._readers_matched():
            self.get_logger().warning(f"publishing without every subscriber after {waited:.1f} s")
        held, self._held = self._held, None
        for p, m in held:
            self.publish(p, m)

    def _problem(self, text: str) -> None:
        if text not in self.problems:
            self.problems = [*self.problems[-19:], text]  # the last 20; a stuck channel says it per block
            self.problem_count += 1
            self.get_logger().warning(text)

    def on_timer(self) -> None:
        values = {
            "sensor": self.sensor_id,
            "blocks_in": self.received[self.sub.topic_name],
            "blocks_out": self.published[self.pub.topic_name],
            "blocks_per_s": f"{self.rate('in', self.received[self.sub.topic_name]):.1f}",
            "departures": self.departures,
            **({"episodes": self.episodes} if self.stream else {}),
            "last_departure": self.last_departure,
            "noise_sigma": self.sigma,
            "problems": self.problem_count,
            "restarts": self.restarts,
        }
        self.publish_diagnostics(
            1 if self.problems else 0, self.problems[-1] if self.problems else "ok", values
        )


class _Dead:
    """A detector that has given up on its pass."""

    def feed(self, samples: Any, first_index: int) -> None:
        return None


class AxleNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_axle")

    def configure(self) -> None:
        """Lifecycle configure: parameters read and checked, publishers and subscriptions opened."""
        v = params.declare(self, "scour_axle")
        try:
            self.cfg = AxleDetectorConfig(v["jitter_s"], v["latency_s"], v["miss_rate"])
        except ValueError as exc:
            raise params.ParamError(str(exc)) from None
        self.seed = v["seed"]
        self.rate_hz = v["sample_rate_hz"]
        from scour_msgs.msg import AxleCrossing, Departure

        self._Departure = Departure
        q = qos_profile
        t_dep = contract.departure(contract.AXLE_DETECTOR)
        self.pub = self.create_publisher(Departure, t_dep.name, q(t_dep.qos))
        t_in = contract.AXLE_CROSSINGS
        self.sub = self.create_subscription(AxleCrossing, t_in.name, self.on_crossing, q(t_in.qos))
        self.counters: dict[int, AxleCounter] = {}
        self.crossings = 0
        self.departures = 0
        self.missed = 0
        self.last_departure = "none"
        self.create_timer(1.0, self.on_timer)
        self.get_logger().info(
            f"axle detector: jitter {self.cfg.jitter_s * 1e3:g} ms, latency {self.cfg.latency_s * 1e3:g} ms, "
            f"miss rate {self.cfg.miss_rate:g}"
        )
        self.on_timer()

    def on_crossing(self, msg: Any) -> None:
        self.received[self.sub.topic_name] += 1
        self.crossings += 1
        pid = int(msg.pass_id)
        counter = self.counters.get(pid)
        if counter is None:
            counter = self.counters[pid] = AxleCounter(self.cfg, self.seed * 100003 + pid)
            for old in [k for k in self.counters if k < pid - 2]:
                self.missed += self.counters.pop(old).missed
        t = counter.feed(Crossing(int(msg.end), int(msg.axle), float(msg.time_s)))
        if t is None:
            return
        dep = self._Departure()
        # The pass's sample 0 in sim time, from the crossing's own stamp and pass time.
        t0 = stamp_to_seconds(msg.header.stamp) - float(msg.time_s)
        dep.header.stamp = seconds_to_stamp(t0 + t)
        dep.header.frame_id = contract.AXLE_DETECTOR
        dep.sensor_id = contract.AXLE_DETECTOR
        dep.pass_id = pid
        dep.departure_time_s = t
        dep.sample_index = max(0, round(t * self.rate_hz))
        dep.detected_at_index = dep.sample_index
        dep.confidence = 1.0
        self.publish(self.pub, dep)
        self.departures += 1
        self.last_departure = f"pass {pid} at {t:.3f} s"
        self.get_logger().info(f"pass {pid}: deck empty at {t:.3f} s (axle count back to zero)")

    def on_timer(self) -> None:
        missed = self.missed + sum(c.missed for c in self.counters.values())
        self.publish_diagnostics(
            1 if missed else 0,
            f"{missed} axles missed" if missed else "ok",
            {
                "crossings": self.crossings,
                "departures": self.departures,
                "last_departure": self.last_departure,
                "axles_missed": missed,
                "restarts": self.restarts,
            },
        )


def main(args: Any = None) -> int:
    return spin_node(SensorNode, None if args is None else [sys.argv[0], *args], kind="scour_sensor")


def axle_main(args: Any = None) -> int:
    """scour-axle: the deck-end axle detector (off by default; sensor_nodes.axle). Counts the axles
    over the entry and exit strips and publishes the departure — the deck empty again — with its
    own timing errors. Never reads ground truth: only what the strips feel (/bridge/raw/axles)."""
    return spin_node(AxleNode, None if args is None else [sys.argv[0], *args], kind="scour_axle")


if __name__ == "__main__":
    sys.exit(main())
