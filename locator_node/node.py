"""scour-locator: buffers every sensor, takes the free vibration after each departure, tracks M1,
M4, M5, M6 against a baseline and publishes modal estimates and scour-location alerts."""

from __future__ import annotations

import signal

# A SIGINT during the heavy imports below ends the process quietly (no import traceback);
# spin_node installs the node's own handlers once it is up.
signal.signal(signal.SIGINT, signal.SIG_DFL)

import functools
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from bridge_model.bridge_file import sensor_names
from locator_node import status
from locator_node.assembler import PassAssembler, PassState, PassWindow
from locator_node.compensate import Conditions, ReadingPairs
from locator_node.liveness import Liveness
from locator_node.setup import locator_from_params
from locator_node.stream import StreamFeed, remember_and_fill, track_local
from locator_node.trust_gate import TrustGate, Verdict
from msgs_schema import contract, identity, params, signing
from msgs_schema.records import episodes_of, modes_msg
from scour_ros.node_base import ScourNode
from scour_ros.runtime import qos_profile, seconds_to_stamp, spin_node, stamp_to_seconds


class LocatorNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_locator")

    def configure(self) -> None:
        """Lifecycle configure: parameters read and checked, publishers and subscriptions opened."""
        v = params.declare(self, "scour_locator")
        self.sensors = sensor_names(v["bridge_file"])  # the bridge file's, else the paper's S1–S4
        self.save_baseline = v["save_baseline_file"]
        self.departure_source = v["departure_source"]
        self.stream = bool(v["stream"])
        self.alert_signer = v["alert_signer"] or "locator"
        try:
            self.alert_key = signing.load_private(v["alert_key"]) if v["alert_key"] else None
        except (OSError, ValueError) as exc:
            raise ValueError(f"scour_locator.alert_key: {exc}") from None
        self.gate = TrustGate(identity.Trust(v["trust_dir"]), self.sensors) if v["trust_dir"] else None
        """--secure: every sensor's host identity is checked against the CA and CRL here."""
        self.unit = "window" if self.stream else "pass"
        """What a decision is called in the log: a pass's window, or a stream's M1 window."""
        self.feed = StreamFeed(self.sensors, v["stuck_samples"]) if self.stream else None
        """A traffic stream's windows and local estimates (locator_node.stream); None for passes."""
        self.thermometer_max_age_s = v["thermometer_max_age_s"]
        self.readings = ReadingPairs(contract.THERMOMETERS)  # type: ignore[arg-type]
        self.locator, loaded = locator_from_params(v)
        if loaded:
            self.get_logger().info(f"baseline loaded from {loaded}")
        self.assembler = PassAssembler(
            self.sensors, v["window_s"], v["departure_grace_s"], v["stuck_samples"], self.departure_source
        )
        self.liveness = Liveness(self.sensors, v["offline_after_s"], time.monotonic())
        self._subscribe()
        self.blocks = {s: 0 for s in self.sensors}
        self.last_departure: dict[str, str] = {}
        self.tally = status.Tally()
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="decide")
        self._pending = 0
        self._worker.submit(self.locator.warm)
        self.create_timer(1.0, self.on_timer)
        learn = f"; baseline from {v['baseline_passes']} {'M1 windows' if self.stream else 'passes'}"
        learn = "; baseline loaded" if loaded else learn
        comp = f" and the thermometers ({v['compensation']})" if self.locator.compensation is not None else ""
        self.get_logger().info(f"listening to {', '.join(self.sensors)}{comp}{learn}")

    def _subscribe(self) -> None:
        from scour_msgs.msg import AccelBlock, Departure, ModalEstimate, ModalEstimates, ScourAlert

        self._ModalEstimate, self._ModalEstimates = ModalEstimate, ModalEstimates
        self._ScourAlert = ScourAlert
        listen = self._listen
        for s in self.sensors:
            listen(contract.sensor(s), AccelBlock, self.on_block)
            if self.stream:
                from scour_msgs.msg import Episodes

                listen(contract.episodes(s), Episodes, self.on_episodes)
            else:
                listen(contract.departure(s), Departure, self.on_departure)
        if self.locator.compensation is not None:
            from sensor_msgs.msg import Temperature

            for name in contract.THERMOMETERS:
                listen(contract.temperature(name), Temperature, functools.partial(self.on_temperature, name))
        if self.departure_source == "axle":
            listen(contract.departure(contract.AXLE_DETECTOR), Departure, self.on_axle_departure)
        if self.gate is not None:
            from scour_msgs.msg import HostIdentity

            listen(contract.IDENTITY, HostIdentity, self.on_identity)
        q = qos_profile
        self.modes_pub = self.create_publisher(ModalEstimates, contract.MODES.name, q(contract.MODES.qos))
        self.alert_pub = self.create_publisher(ScourAlert, contract.ALERTS.name, q(contract.ALERTS.qos))

    def _listen(self, topic: Any, msg_type: Any, callback: Any) -> None:
        """Subscribe ``callback`` to a contract topic with its QoS."""
        self.create_subscription(msg_type, topic.name, callback, qos_profile(topic.qos))

    # -- inputs ---------------------------------------------------------------------------
    def on_block(self, msg: Any) -> None:
        s = msg.sensor_id
        if s not in self.blocks:
            return
        self.blocks[s] += 1
        self.took_block(contract.sensor(s).name)
        now = time.monotonic()
        back = self.liveness.heard(
            s, int(msg.pass_id), int(msg.first_index) + len(msg.accel), float(msg.sample_rate_hz), now
        )
        if back:
            self._note(back)
        if self.gate is not None and not self.gate.admit(s, msg, now):
            return
        self._use_block(msg)

    def _use_block(self, msg: Any) -> None:
        s, pid = msg.sensor_id, int(msg.pass_id)
        if self.feed is not None:
            self._stream_block(msg)
            return
        departure = None
        if msg.departure_index >= 0:
            departure = (int(msg.departure_index), int(msg.departure_detected_at))
            st = self.assembler.state(pid)
            if not st.done and s not in st.departures:
                self.last_departure[s] = f"pass {pid} at sample {departure[0]}"
        notes = self.assembler.add_block(
            s, pid, int(msg.first_index), np.asarray(msg.accel, dtype=np.float64),
            stamp_to_seconds(msg.header.stamp), float(msg.sample_rate_hz), departure, time.monotonic(),
        )  # fmt: skip
        if notes is None:
            return
        for note in notes:
            self._note(note)
        for w in self.assembler.ready(pid, self.online(), self._absent()):
            self._submit(w)

    # -- a traffic stream -----------------------------------------------------------------
    def _stream_block(self, msg: Any) -> None:
        assert self.feed is not None
        accel, fs = np.asarray(msg.accel, dtype=np.float64), float(msg.sample_rate_hz)
        taken, notes = self.feed.add_block(
            msg.sensor_id, int(msg.first_index), accel, fs, stamp_to_seconds(msg.header.stamp)
        )
        for note in notes:
            self._note(note)
        if taken:
            self._stream_take()

    def on_episodes(self, msg: Any) -> None:
        """A sensor's loud episodes and how far they are told: the windows it makes final."""
        assert self.feed is not None
        s = str(msg.sensor_id)
        self.received[contract.episodes(s).name] += 1
        notes = self.feed.add_episodes(s, int(msg.through_index), episodes_of(msg), float(msg.sample_rate_hz))
        for note in notes:
            self._note(note)
        if not notes:
            self._stream_take()

    def _stream_take(self) -> None:
        """Every window that became final: a used M1 window is decided (every mode from its
        start, as a pass's window); a used local window has its mode tracked; a cut one is
        reported as such."""
        assert self.feed is not None
        fs, t0 = self.feed.windows.fs or 1000.0, self.feed.t0 or 0.0
        for pid, w, cut in self.feed.take(self.online()):
            st = PassState(t0=t0, fs=fs, done=True)
            if cut:
                self._publish_bad(pid, st, w.start_index, w.n, cut, quiet=True)
                continue
            conditions, why = self._conditions(t0 + w.start_index / fs)
            problems = [*w.problems, *([why] if why else [])]
            samples = {} if why else w.samples
            self._pending += 1
            if w.mode == "M1":
                args = (pid, st, samples, problems, w.start_index, w.n, conditions)
                self._worker.submit(self._decide_safely, *args)
            else:
                self._worker.submit(
                    self._track_safely, pid, st, w.mode, samples, problems, w.start_index, w.n
                )

    def _track_local(
        self, pid: int, st: PassState, mode: str, samples: dict[str, np.ndarray], problems: list[str],
        start: int, n: int,
    ) -> None:  # fmt: skip
        """A local mode's own window (its sensor only): its frequency on /scour/modes, against the
        learnt baseline where there is one; decisions stay with the M1 windows."""
        assert self.feed is not None
        t_end = st.t0 + start / st.fs + n / st.fs
        found, bad = track_local(self.locator, mode, samples, st.fs, problems, t_end, self.feed.recent)
        estimates = [
            {"sensor_id": sensor, "mode": mode, "frequency_hz": est.frequency_hz, "damping_ratio":
             est.damping_ratio, "quality": est.quality, "valid": bool(est.valid), "shift_percent": shift}
            for sensor, est, shift in found
        ]  # fmt: skip
        reason = "; ".join([f"{mode} window (local mode only)", *bad])
        self.publish(self.modes_pub, self._estimates_msg(pid, st, start, n, not bad, reason, estimates))

    def _estimates_msg(
        self, pid: int, st: PassState, start: int, n: int, ok: bool, reason: str, estimates: Any = ()
    ) -> Any:
        """/scour/modes for the window of ``n`` samples from ``start``."""
        t_start = st.t0 + start / st.fs
        t_end = t_start + n / st.fs
        args = (pid, (t_start, t_end), seconds_to_stamp(t_end), ok, reason, list(estimates))
        return modes_msg(self._ModalEstimates, self._ModalEstimate, *args)

    def on_temperature(self, name: str, msg: Any) -> None:
        """A thermometer reading (sim time): kept until a window asks for the conditions."""
        self.received[contract.temperature(name).name] += 1
        late = self.readings.late
        self.readings.add(name, stamp_to_seconds(msg.header.stamp) / 86_400.0, float(msg.temperature))
        if self.readings.late > late and self.readings.late in (1, 10, 100):
            self._note(f"{name} thermometer: {self.readings.late} reading(s) came after newer ones (dropped)")

    def _conditions(self, t_start_s: float) -> tuple[Conditions | None, str]:
        """The thermometers at a window's start, or why there are none to decide it with."""
        if self.locator.compensation is None:
            return None, ""
        return self.readings.window_conditions(t_start_s, self.thermometer_max_age_s)

    def on_axle_departure(self, msg: Any) -> None:
        """The axle detector's departure (departure_source 'axle'): the one the windows start at."""
        self.received[contract.departure(contract.AXLE_DETECTOR).name] += 1
        pid = int(msg.pass_id)
        st = self.assembler.state(pid)
        if st.done or st.axle_departure_s is not None:
            return
        st.axle_departure_s = float(msg.departure_time_s)
        self.last_departure[contract.AXLE_DETECTOR] = f"pass {msg.pass_id} at {st.axle_departure_s:.3f} s"
        if st.buffers and (w := self.assembler.take(pid, st, self.online(), self._absent())) is not None:
            self._submit(w)

    def on_departure(self, msg: Any) -> None:
        # Decisions use the departures carried in-band on the sensor blocks (on_block); the
        # event topic is counted here for diagnostics only.
        self.received[f"/bridge/sensor/{msg.sensor_id}/departure"] += 1
        if self.assembler.count_departure_report(str(msg.sensor_id), int(msg.pass_id)) == 2:
            self._note(f"pass {msg.pass_id}: {msg.sensor_id}: departure reported twice (de-duplicated)")

    # -- processing -----------------------------------------------------------------------
    def _submit(self, w: PassWindow) -> None:
        """A pass the assembler let go: flagged at once if it has no window, else decided on the
        worker thread, in pass order (identification and the first FE inversion take seconds,
        and the executor must keep taking blocks, timing sensors out and publishing meanwhile)."""
        if w.unusable:
            self._publish_bad(w.pass_id, w.state, 0, 0, w.unusable)
            return
        windows, problems = w.windows, list(w.problems)
        conditions, why = self._conditions(w.state.t0 + w.start / w.state.fs)
        if why:
            problems.append(why)
            windows = {}  # not decided: a compensated locator without its thermometers is blind
        self._pending += 1
        self._worker.submit(
            self._decide_safely, w.pass_id, w.state, windows, problems, w.start, w.n, conditions
        )

    def _decide_safely(self, *args: Any) -> None:
        try:
            self._decide(*args)
        except Exception as exc:  # never a silent death of the decisions
            self.get_logger().error(f"{self.unit} {args[0]}: decision failed: {type(exc).__name__}: {exc}")
            self._publish_bad(args[0], args[1], args[4], args[5], f"decision failed: {exc}")
        finally:
            self._pending -= 1
            self._publish_status()  # every decision shows on /diagnostics at once

    def _track_safely(self, *args: Any) -> None:
        try:
            self._track_local(*args)
        except Exception as exc:
            self.get_logger().error(f"window {args[0]}: tracking failed: {type(exc).__name__}: {exc}")
        finally:
            self._pending -= 1

    def _decide(
        self, pass_id: int, st: PassState, windows: dict[str, np.ndarray], problems: list[str],
        start: int, n: int, conditions: Conditions | None = None,
    ) -> None:  # fmt: skip
        ok = not problems
        if not ok and not windows:
            self._publish_bad(pass_id, st, start, n, "; ".join(problems))
            return
        # While learning, the sensors whose windows are sound teach the baseline; a sensor's bad or
        # missing window never does (a sensor lost from the start must not stop the learning).
        identified = self.locator.identify_all(windows, st.fs)
        if self.feed is not None:
            t_win = st.t0 + start / st.fs
            identified, filled = remember_and_fill(self.locator.plan, identified, self.feed.recent, t_win)
            if filled:
                self.get_logger().info(f"window {pass_id}: {', '.join(filled)} from the latest local window")
        result = self.locator.decide(identified, conditions)
        sensors = ", ".join(sorted(windows))
        self.tally.decided(f"{self.unit} {pass_id}", ok, sensors, problems, bool(result.undecided))
        reasons, notes = status.window_reasons(result, problems)
        for note in notes:
            self._note(f"{self.unit} {pass_id}: {note}")
        estimates = [status.estimate_fields(e) for e in result.estimates]
        msg = self._estimates_msg(pass_id, st, start, n, ok, "; ".join(reasons), estimates)
        self.publish(self.modes_pub, msg)
        if result.learning and not self.locator.learning():
            self._report_learnt()
        if result.alerting:
            t_start, t_end = msg.window_start_s, msg.window_end_s
            alert = status.alert_of(result, pass_id, t_start, t_end, self.stream_rates())
            out = alert.to_msg(self._ScourAlert, seconds_to_stamp(t_end))
            if self.alert_key is not None:
                out.signer = self.alert_signer
                out.signature = signing.sign(out, self.alert_key, self.alert_signer)
            self.publish(self.alert_pub, out)
            self.tally.alerts += 1
            self.get_logger().warning(alert.text())
        else:
            line = status.decision_line(result, self.locator, self.unit, pass_id, start, sensors, msg.reason)
            self.get_logger().info(line)

    def _publish_bad(
        self, pass_id: int, st: PassState, start: int, n: int, reason: str, quiet: bool = False
    ) -> None:
        """A window not used, and why; ``quiet``: an expected one (a stream's cut), only on /scour/modes."""
        if not quiet:
            self.get_logger().warning(f"{self.unit} {pass_id}: window not used: {reason}")
        self.publish(self.modes_pub, self._estimates_msg(pass_id, st, start, n, False, reason))
        self.tally.flagged(f"{self.unit} {pass_id}", reason, quiet)

    @property
    def _refused(self) -> dict[str, str]:
        return self.gate.untrusted if self.gate is not None else {}

    def online(self) -> list[str]:
        return self.liveness.online(self._refused)

    def _absent(self) -> dict[str, str]:
        return self.liveness.absent(self._refused)

    # -- host identities (--secure) -----------------------------------------------------------
    def on_identity(self, msg: Any) -> None:
        assert self.gate is not None
        verdict = self.gate.on_identity(str(msg.sensor), msg)
        if verdict is None:
            self._note(f"identity for an unknown sensor {str(msg.sensor)!r} ignored")
            return
        self._apply(verdict)

    def _apply(self, v: Verdict) -> None:
        """A host accepted (its held blocks are used now) or refused (offline, its data of
        unfinished passes dropped, the rest decide)."""
        if v.refused:
            self.assembler.drop_sensor(v.sensor)
            if v.note:
                self._note(f"{v.sensor} offline ({v.note}); locating with {', '.join(self.online())}")
            return
        if v.note:
            self._note(v.note)
        for m in v.released:
            self._use_block(m)

    def _note(self, text: str) -> None:
        self.tally.note(text)
        self.get_logger().warning(text)

    def on_timer(self) -> None:
        now = time.monotonic()
        live = self.liveness
        live.clock(now)
        if self.gate is not None:
            for verdict in self.gate.check(now, live.resumed):
                self._apply(verdict)
        for note in live.find_offline(now, self._refused, self.online):
            self._note(note)
        # A pass that no block has reached for offline_after_s is over as it stands (its last
        # departure never seen, or its sensors gone): decide it now rather than wait forever.
        for w in self.assembler.stale(
            live.offline_after_s, lambda t: live.since(t, now), self.online(), self._absent()
        ):
            self._submit(w)
        self._publish_status()

    def _report_learnt(self) -> None:
        """The baseline is complete: say what it learnt and save it (``status.learnt_report``)."""
        for kind, text in status.learnt_report(self.locator, self.save_baseline):
            log = self._note if kind == "note" else self.get_logger().info
            log(text)

    def stream_rates(self) -> dict[str, float]:
        """Used windows per hour of stream so far, per mode (a stream only)."""
        return status.stream_rates(self.feed.windows if self.feed else None, self.online())

    def _publish_status(self) -> None:
        now = time.monotonic()
        gone = sorted({*self.liveness.offline, *self._refused})
        # Pending first: read after the counts, a decision ending on the worker meanwhile could
        # show its pass counted and none pending, yet the alert count from before its alert.
        pending = self._pending
        values: dict[str, Any] = {
            **self.tally.values(),
            # Passes reported on /scour/modes (decided or flagged): with "alerts", a listener knows
            # when it holds every alert of the passes it has seen (scourwatch run's monitor).
            "passes_reported": self.published[self.modes_pub.topic_name],
            **status.baseline_values(self.locator),
            "offline": ",".join(gone) or "none",
            "alerts_signed_by": self.alert_signer if self.alert_key is not None else "nobody (unsigned)",
            "decisions_pending": pending,
            "last_window": self.tally.last_window or "none",
            **status.stream_values(self.feed.windows if self.feed else None, self.online()),
            **status.model_values(self.locator),
            **status.compensation_values(self.locator, self.readings),
        }
        for s in self.sensors:
            rate = self.rate(s, self.blocks[s])
            values |= status.sensor_values(s, self.blocks[s], rate, self.liveness, now, self.last_departure)
            if self.gate is not None:
                values[f"{s}_host"] = self.gate.host_status(s)
        t = self.tally
        if t.notes:
            values["last_note"] = t.notes[-1]
        self.publish_diagnostics(*status.level_and_message(gone, t.last_problem, t.notes), values)

    def goodbye(self) -> None:
        self._worker.shutdown(wait=True)  # the decisions already taken get published first
        super().goodbye()

    def stats(self) -> dict[str, Any]:
        u = self.locator.update
        return {
            **super().stats(),
            "blocks": dict(self.blocks),
            "windows": self.tally.windows,
            "model_update": None if u is None else u.to_json(),
        }


def main(args: Any = None) -> int:
    return spin_node(LocatorNode, None if args is None else [sys.argv[0], *args], kind="scour_locator")


if __name__ == "__main__":
    sys.exit(main())
