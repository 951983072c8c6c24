"""scour-locator: buffers every sensor, takes the free vibration after each departure, tracks M1,
M4, M5, M6 against a baseline and publishes modal estimates and scour-location alerts."""

from __future__ import annotations

import signal

# A Ctrl-C (or the launcher's SIGINT) that lands while the heavy imports below are still running
# ends the process quietly instead of printing an import traceback; spin_node installs the
# node's own handlers once it is up.
signal.signal(signal.SIGINT, signal.SIG_DFL)

import functools
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bridge_model.config import BridgeConfig
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise
from bridge_model.names import SUPPORTS
from locator_node.baseline import Baseline
from locator_node.buffer import SensorBuffer, WindowError, window_start
from locator_node.compensate import Compensation, Conditions, ReadingPairs
from locator_node.locate import Locator, LocatorConfig
from locator_node.stream import LOCAL_MODES, StreamWindows, fill_from_recent
from msgs_schema import contract, identity, params, signing
from msgs_schema.records import Alert, Episode
from scour_ros.node_base import ScourNode
from scour_ros.runtime import qos_profile, seconds_to_stamp, spin_node, stamp_to_seconds


@dataclass
class PassState:
    buffers: dict[str, SensorBuffer] = field(default_factory=dict)
    departures: dict[str, tuple[int, int]] = field(default_factory=dict)
    """sensor → (departure sample index, index at which it was detected)."""
    t0: float = 0.0
    """Sim time of the pass's sample 0, s."""
    fs: float = 1000.0
    done: bool = False
    last_wall: float = 0.0
    """Monotonic time this pass last received a block."""
    second_departure: set[str] = field(default_factory=set)
    axle_departure_s: float | None = None
    """Pass-relative departure the axle detector reported (departure_source 'axle')."""


DAY_S = 86_400.0
NEVER_HEARD_S = 10.0
"""A sensor never heard from is offline this long after the first block from any sensor."""
STALL_S = 2.0
"""The 1 s status timer this late means the node itself was stalled, not its inputs silent."""
OFFLINE_LEAD_S = 2.0
"""A silent sensor is offline only once another's data is this much signal ahead of its own."""
HELD_BLOCKS = 400
"""--secure: blocks of a sensor whose identity has not arrived yet, kept until it does (100 s at
4 blocks/s); beyond, the oldest go."""
NO_IDENTITY_S = 10.0
"""--secure: a sensor whose blocks come without a host identity this long is refused."""


class LocatorNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_locator")
        v = params.declare(self, "scour_locator")
        self.window_s = v["window_s"]
        self.grace_s = v["departure_grace_s"]
        self.offline_after_s = v["offline_after_s"]
        self.stuck_samples = v["stuck_samples"]
        self.save_baseline = v["save_baseline_file"]
        self.departure_source = v["departure_source"]
        self.stream = bool(v["stream"])
        self.alert_signer = v["alert_signer"] or "locator"
        try:
            self.alert_key = signing.load_private(v["alert_key"]) if v["alert_key"] else None
        except (OSError, ValueError) as exc:
            raise ValueError(f"scour_locator.alert_key: {exc}") from None
        self.trust = identity.Trust(v["trust_dir"]) if v["trust_dir"] else None
        """--secure: every sensor's host identity is checked against the CA and CRL here."""
        self.identities: dict[str, Any] = {}
        self.verified: set[str] = set()
        self.untrusted: dict[str, str] = {}
        """Sensor → why its host is refused (its blocks are not used; it is offline)."""
        self.held: dict[str, list[Any]] = {}
        """Blocks of a sensor whose identity has not yet been checked (--secure)."""
        self.held_since: dict[str, float] = {}
        self.unit = "window" if self.stream else "pass"
        """What a decision is called in the log: a pass's window, or a stream's M1 window."""
        self.sw = StreamWindows(contract.SENSORS, stuck_samples=self.stuck_samples) if self.stream else None
        """A traffic stream's windows (locator_node.stream); None for passes."""
        self.stream_t0: float | None = None
        """Sim time of the stream's sample 0, s (from the first block's stamp)."""
        self.stream_reports = 0
        self.recent_local: dict[tuple[str, str], tuple[float, Any]] = {}
        """(mode, sensor) → (end of its latest local window, s; its estimate): a stream's M1
        window that misses a local mode takes it from there (locator_node.stream.fill_from_recent)."""
        """Windows reported on /scour/modes (their pass_id: used and cut, every mode)."""
        baseline = None
        bfile = v["baseline_file"]
        if bfile and Path(bfile).exists():
            baseline = Baseline.load(bfile)
            self.get_logger().info(f"baseline loaded from {bfile}")
        reference = summarise(assemble(BridgeConfig())).frequencies_hz
        self.compensation_model = v["compensation"]
        self.thermometer_max_age_s = v["thermometer_max_age_s"]
        compensation = None
        if self.compensation_model != "none":
            saved = baseline.compensation if baseline is not None else None
            compensation = (
                Compensation.from_json(saved, self.compensation_model)
                if saved
                else Compensation(self.compensation_model)
            )
        self.readings = ReadingPairs(contract.THERMOMETERS)  # type: ignore[arg-type]
        self.locator = Locator(
            reference,
            LocatorConfig(
                baseline_passes=v["baseline_passes"],
                false_alarm_rate=v["false_alarm_rate"],
                persist=v["persist"],
                method=v["method"],
                location_log10_odds=v["location_log10_odds"],
            ),
            baseline,
            compensation=compensation,
        )
        from scour_msgs.msg import AccelBlock, Departure, ModalEstimate, ModalEstimates, ScourAlert

        self._ModalEstimate, self._ModalEstimates, self._ScourAlert = (
            ModalEstimate,
            ModalEstimates,
            ScourAlert,
        )
        q = qos_profile
        for s in contract.SENSORS:
            self.create_subscription(
                AccelBlock, contract.sensor(s).name, self.on_block, q(contract.sensor(s).qos)
            )
            if self.stream:
                from scour_msgs.msg import Episodes

                t_ep = contract.episodes(s)
                self.create_subscription(Episodes, t_ep.name, self.on_episodes, q(t_ep.qos))
            else:
                self.create_subscription(
                    Departure, contract.departure(s).name, self.on_departure, q(contract.departure(s).qos)
                )
        if compensation is not None:
            from sensor_msgs.msg import Temperature

            for name in contract.THERMOMETERS:
                t = contract.temperature(name)
                self.create_subscription(
                    Temperature, t.name, functools.partial(self.on_temperature, name), q(t.qos)
                )
        if self.departure_source == "axle":
            t_axle = contract.departure(contract.AXLE_DETECTOR)
            self.create_subscription(Departure, t_axle.name, self.on_axle_departure, q(t_axle.qos))
        if self.trust is not None:
            from scour_msgs.msg import HostIdentity

            t_id = contract.IDENTITY
            self.create_subscription(HostIdentity, t_id.name, self.on_identity, q(t_id.qos))
        self.modes_pub = self.create_publisher(ModalEstimates, contract.MODES.name, q(contract.MODES.qos))
        self.alert_pub = self.create_publisher(ScourAlert, contract.ALERTS.name, q(contract.ALERTS.qos))
        self.passes: dict[int, PassState] = {}
        self.latest_pass: dict[str, int] = {}
        self.blocks = {s: 0 for s in contract.SENSORS}
        self.windows_done = 0
        self.alerts = 0
        self.last_problem = ""
        self._started = time.monotonic()
        self.last_wall: dict[str, float] = {}
        """Sensor → monotonic time its last block arrived."""
        self.first_wall: dict[str, float] = {}
        """Sensor → monotonic time its first block arrived in this life."""
        self.newest: dict[str, tuple[int, int, float]] = {}
        """Sensor → (pass, end sample index, sample rate) of its newest block: how far its data has got."""
        self.offline: set[str] = set()
        self.departure_reports: dict[tuple[str, int], int] = {}
        self.last_departure: dict[str, str] = {}
        self.windows_bad = 0
        self.undecided = 0
        """Windows that could not be decided, or whose alarm no scour state explained."""
        self.last_window = ""
        self.notes: list[str] = []
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="decide")
        self._pending = 0
        self._worker.submit(self._warm)
        self._last_tick = time.monotonic()
        self._resumed = 0.0
        """Monotonic time the node last came out of a stall (its timer late by > STALL_S)."""
        self.create_timer(1.0, self.on_timer)
        self.get_logger().info(
            f"listening to {', '.join(contract.SENSORS)}"
            + (f" and the thermometers ({self.compensation_model})" if compensation is not None else "")
            + (
                "; baseline loaded"
                if baseline is not None
                else f"; baseline from {v['baseline_passes']} {'M1 windows' if self.stream else 'passes'}"
            )
        )

    # -- inputs ---------------------------------------------------------------------------
    def _pass(self, pass_id: int) -> PassState:
        st = self.passes.get(pass_id)
        if st is None:
            st = self.passes[pass_id] = PassState()
        return st

    def on_block(self, msg: Any) -> None:
        s = msg.sensor_id
        if s not in self.blocks:
            return
        self.blocks[s] += 1
        self.took_block(contract.sensor(s).name)
        self.last_wall[s] = time.monotonic()
        self.first_wall.setdefault(s, self.last_wall[s])
        end = (int(msg.pass_id), int(msg.first_index) + len(msg.accel), float(msg.sample_rate_hz))
        if s not in self.newest or end[:2] > self.newest[s][:2]:
            self.newest[s] = end
        if s in self.offline:
            self.offline.discard(s)
            self._note(f"{s} back online")
        if self.trust is not None and s not in self.verified:
            if s not in self.untrusted:  # not yet checked: kept until its identity is
                held = self.held.setdefault(s, [])
                self.held_since.setdefault(s, time.monotonic())
                held.append(msg)
                del held[:-HELD_BLOCKS]
            return
        self._use_block(msg)

    def _use_block(self, msg: Any) -> None:
        s = msg.sensor_id
        if self.sw is not None:
            self._stream_block(msg)
            return
        st = self._pass(msg.pass_id)
        st.last_wall = time.monotonic()
        if st.done:
            return
        if s not in st.buffers:
            st.buffers[s] = SensorBuffer(msg.sample_rate_hz, self.stuck_samples)
            if len(st.buffers) == 1:
                st.fs = msg.sample_rate_hz
                st.t0 = stamp_to_seconds(msg.header.stamp) - int(msg.first_index) / msg.sample_rate_hz
        buf = st.buffers[s]
        n_notes = len(buf.notes)
        buf.add(
            int(msg.first_index), np.asarray(msg.accel, dtype=np.float64), stamp_to_seconds(msg.header.stamp)
        )
        for note in buf.notes[n_notes:]:
            self._note(f"pass {msg.pass_id}: {s}: {note}")
        if msg.departure_index >= 0:
            # In-band: in order with this sensor's samples, so the decision below never races.
            dep = (int(msg.departure_index), int(msg.departure_detected_at))
            if s not in st.departures:
                st.departures[s] = dep
                self.last_departure[s] = f"pass {msg.pass_id} at sample {dep[0]}"
            elif dep[0] != st.departures[s][0] and s not in st.second_departure:
                st.second_departure.add(s)
                self._note(
                    f"pass {msg.pass_id}: {s}: second departure at sample {dep[0]} ignored "
                    f"(first at {st.departures[s][0]})"
                )
        # Each sensor's stream is in order: once every sensor has sent data of a newer pass, an
        # older pass is complete as it stands (whatever one fast sensor has already moved on to).
        self.latest_pass[s] = max(self.latest_pass.get(s, -1), int(msg.pass_id))
        newest_everywhere = min(self.latest_pass.get(x, -1) for x in self.online())
        for pid, old in list(self.passes.items()):
            if pid < newest_everywhere and not old.done:
                self._try_process(pid, old, final=True)
        self._try_process(msg.pass_id, st)

    # -- a traffic stream -----------------------------------------------------------------
    def _stream_block(self, msg: Any) -> None:
        assert self.sw is not None
        fs = float(msg.sample_rate_hz)
        if self.stream_t0 is None:
            self.stream_t0 = stamp_to_seconds(msg.header.stamp) - int(msg.first_index) / fs
        n_notes = len(self.sw.notes)
        try:
            self.sw.add_block(
                msg.sensor_id, int(msg.first_index), np.asarray(msg.accel, dtype=np.float64), fs
            )
        except ValueError as exc:
            self._note(f"{msg.sensor_id}: block not used: {exc}")
            return
        for note in self.sw.notes[n_notes:]:
            self._note(f"stream: {note}")
        self._stream_take()

    def on_episodes(self, msg: Any) -> None:
        """A sensor's loud episodes and how far they are told: the windows it makes final."""
        assert self.sw is not None
        s = str(msg.sensor_id)
        self.received[contract.episodes(s).name] += 1
        eps = [
            Episode(int(a), int(b), int(c), float(h), float(t))
            for a, b, c, h, t in zip(
                msg.start_index, msg.end_index, msg.date_index, msg.head_peak, msg.tail_peak, strict=False
            )
        ]
        try:
            self.sw.add_episodes(s, int(msg.through_index), eps, float(msg.sample_rate_hz))
        except ValueError as exc:
            self._note(f"{s}: episodes not used: {exc}")
            return
        self._stream_take()

    def _stream_take(self) -> None:
        """Every window that became final: a used M1 window is decided (every mode from its
        start, as a pass's window); a used local window has its mode tracked; a cut one is
        reported as such."""
        assert self.sw is not None
        fs = self.sw.fs or 1000.0
        t0 = self.stream_t0 or 0.0
        for w in self.sw.take(self.online()):
            pid = self.stream_reports
            self.stream_reports += 1
            st = PassState(t0=t0, fs=fs, done=True)
            if not w.used:
                cut = (w.cut_at_s or 0.0) - w.start_index / fs
                self._publish_bad(
                    pid, st, w.start_index, w.n,
                    f"{w.mode} window cut {cut:.2f} s in (a vehicle came on; it needs {w.n / fs:g} s)",
                    quiet=True,
                )  # fmt: skip
                continue
            conditions, why = self._conditions(t0 + w.start_index / fs)
            problems = [*w.problems, *([why] if why else [])]
            samples = {} if why else w.samples
            self._pending += 1
            if w.mode == "M1":
                self._worker.submit(
                    self._decide_safely, pid, st, samples, problems, w.start_index, w.n, conditions
                )
            else:
                self._worker.submit(
                    self._track_safely, pid, st, w.mode, samples, problems, w.start_index, w.n
                )

    def _track_safely(self, *args: Any) -> None:
        try:
            self._track_local(*args)
        except Exception as exc:
            self.get_logger().error(f"window {args[0]}: tracking failed: {type(exc).__name__}: {exc}")
        finally:
            self._pending -= 1

    def _track_local(
        self, pid: int, st: PassState, mode: str, samples: dict[str, np.ndarray], problems: list[str],
        start: int, n: int,
    ) -> None:  # fmt: skip
        """A local mode's own window (its sensor only): its frequency on /scour/modes, against the
        learnt baseline where there is one; decisions stay with the M1 windows."""
        msg = self._ModalEstimates()
        t_start = st.t0 + start / st.fs
        msg.header.stamp = seconds_to_stamp(t_start + n / st.fs)
        msg.pass_id = pid
        msg.window_start_s, msg.window_end_s = t_start, t_start + n / st.fs
        ref = self.locator.learnt_hz or self.locator.reference_hz
        found: dict[str, float] = {}
        bad = []
        for m in self.locator.plan:
            if m.mode != mode:
                continue
            if m.sensor not in samples:
                bad += [p for p in problems if p.startswith(m.sensor)]
                continue
            est = self.locator.identify(m, samples[m.sensor], st.fs, found)
            if est is None:
                continue
            if est.valid:
                self.recent_local[(mode, m.sensor)] = (t_start + n / st.fs, est)
            e = self._ModalEstimate()
            e.sensor_id, e.mode = m.sensor, mode
            e.frequency_hz, e.damping_ratio, e.quality = est.frequency_hz, est.damping_ratio, est.quality
            e.valid = bool(est.valid)
            e.shift_percent = 100.0 * (est.frequency_hz / ref[mode] - 1.0) if mode in ref else 0.0
            msg.estimates.append(e)
        msg.window_ok = not bad
        msg.reason = "; ".join([f"{mode} window (local mode only)", *bad])
        self.publish(self.modes_pub, msg)

    def on_temperature(self, name: str, msg: Any) -> None:
        """A thermometer reading (sim time): kept until a window asks for the conditions."""
        self.received[contract.temperature(name).name] += 1
        late = self.readings.late
        self.readings.add(name, stamp_to_seconds(msg.header.stamp) / DAY_S, float(msg.temperature))
        if self.readings.late > late and self.readings.late in (1, 10, 100):
            self._note(f"{name} thermometer: {self.readings.late} reading(s) came after newer ones (dropped)")

    def _conditions(self, t_start_s: float) -> tuple[Conditions | None, str]:
        """The thermometers at a window's start, or why there are none to decide it with."""
        if self.locator.compensation is None:
            return None, ""
        c = self.readings.conditions(t_start_s / DAY_S)
        last = self.readings.thermometers.last_time_days
        if c is None or last is None:
            return None, "no thermometer reading yet (the compensation needs /bridge/temperature/*)"
        age_s = t_start_s - last * DAY_S
        if age_s > self.thermometer_max_age_s:
            limit = self.thermometer_max_age_s
            return None, f"newest thermometer reading {age_s:.0f} s before the window (> {limit:g} s)"
        return c, ""

    def on_axle_departure(self, msg: Any) -> None:
        """The axle detector's departure (departure_source 'axle'): the one the windows start at."""
        self.received[contract.departure(contract.AXLE_DETECTOR).name] += 1
        st = self._pass(int(msg.pass_id))
        if st.done or st.axle_departure_s is not None:
            return
        st.axle_departure_s = float(msg.departure_time_s)
        self.last_departure[contract.AXLE_DETECTOR] = f"pass {msg.pass_id} at {st.axle_departure_s:.3f} s"
        if st.buffers:
            self._try_process(int(msg.pass_id), st)

    def on_departure(self, msg: Any) -> None:
        # Decisions use the departures carried in-band on the sensor blocks (on_block); the
        # event topic is counted here for diagnostics only.
        self.received[f"/bridge/sensor/{msg.sensor_id}/departure"] += 1
        key = (str(msg.sensor_id), int(msg.pass_id))
        self.departure_reports[key] = self.departure_reports.get(key, 0) + 1
        if self.departure_reports[key] == 2:
            self._note(f"pass {msg.pass_id}: {msg.sensor_id}: departure reported twice (de-duplicated)")

    # -- processing -----------------------------------------------------------------------
    def _try_process(self, pass_id: int, st: PassState, final: bool = False) -> None:
        if st.done:
            return
        n = round(self.window_s * st.fs)
        expected = self.online()
        ends = [st.buffers[x].end_index for x in expected if x in st.buffers] or [0]
        start = self._window_start(st, expected, ends, final)
        if start is None:
            if final:
                st.done = True
                source = "the axle detector" if self.departure_source == "axle" else "any sensor"
                self._publish_bad(pass_id, st, 0, 0, f"no departure detected by {source}")
            return
        if not final and (any(x not in st.buffers for x in expected) or min(ends) < start + n):
            return
        st.done = True
        windows: dict[str, np.ndarray] = {}
        problems: list[str] = []
        for s in contract.SENSORS:
            buf = st.buffers.get(s)
            if buf is None:
                why = "offline" if s in self.offline else "no data"
                problems.append(f"{s}: {'untrusted' if s in self.untrusted else why}")
                continue
            if buf.problems:  # unrepairable (a clock jump, a duplicate that differs): not used
                problems += [f"{s}: {p}" for p in buf.problems]
                continue
            try:
                windows[s] = buf.window(start, n)
            except WindowError as exc:
                problems.append(f"{s}: {exc}")
        for pid in [k for k in self.passes if k < pass_id - 2]:
            del self.passes[pid]
        for key in [k for k in self.departure_reports if k[1] < pass_id - 2]:
            del self.departure_reports[key]
        # The decision runs on one worker thread, in pass order: identification and the first
        # FE inversion take seconds, and the executor must keep taking blocks, timing sensors
        # out and publishing diagnostics meanwhile.
        conditions, why = self._conditions(st.t0 + start / st.fs)
        if why:
            problems.append(why)
            windows = {}  # not decided: a compensated locator without its thermometers is blind
        self._pending += 1
        self._worker.submit(self._decide_safely, pass_id, st, windows, problems, start, n, conditions)

    def _window_start(self, st: PassState, expected: list[str], ends: list[int], final: bool) -> int | None:
        """The sample the pass's window starts at, once it can be known (None: not yet, or never)."""
        if self.departure_source == "axle":
            return None if st.axle_departure_s is None else max(0, round(st.axle_departure_s * st.fs))
        if not st.departures:
            return None
        # Departures detected within departure_grace_s of the first detection count. With every
        # sensor's departure in, the decision needs no waiting and no clock: the same data gives
        # the same window, live or replayed at any rate. Only when one is missing does it wait,
        # until every sensor's data is a further second past the grace (a sensor that has not
        # detected by then has missed it).
        first_detected = min(d for _, d in st.departures.values())
        bound = first_detected + round(self.grace_s * st.fs)
        all_in = all(x in st.departures for x in expected)
        waited = all(x in st.buffers for x in expected) and min(ends) >= bound + round(st.fs)
        if not (all_in or waited or final):
            return None
        return window_start([i for i, d in st.departures.values() if d <= bound], st.fs)

    def _warm(self) -> None:
        """Each support's shift-versus-depth curves in every candidate model (a few seconds of
        eigen-solves), before the first alarm; nothing while the baseline (and so the model) is
        still being learnt."""
        if self.locator.learning():
            return
        for model in self.locator.shift_models:
            for support in SUPPORTS:
                for mode in ("M1", "M4", "M5", "M6"):
                    model.curve(support, mode)

    def _decide_safely(self, *args: Any) -> None:
        try:
            self._decide(*args)
        except Exception as exc:  # never a silent death of the decisions
            self.get_logger().error(f"{self.unit} {args[0]}: decision failed: {type(exc).__name__}: {exc}")
            self._publish_bad(args[0], args[1], args[4], args[5], f"decision failed: {exc}")
        finally:
            self._pending -= 1
            self._publish_status()  # every decision shows on /diagnostics at once

    def _decide(
        self,
        pass_id: int,
        st: PassState,
        windows: dict[str, np.ndarray],
        problems: list[str],
        start: int,
        n: int,
        conditions: Conditions | None = None,
    ) -> None:
        ok = not problems
        if not ok and not windows:
            self._publish_bad(pass_id, st, start, n, "; ".join(problems))
            return
        # While learning, the sensors whose windows are sound teach the baseline; a sensor's bad or
        # missing window never does (a sensor lost from the start must not stop the learning).
        identified = self.locator.identify_all(windows, st.fs)
        if self.stream:
            t_win = st.t0 + start / st.fs
            for m, est in zip(self.locator.plan, identified, strict=True):
                if m.mode in LOCAL_MODES and est is not None and est.valid:
                    self.recent_local[(m.mode, m.sensor)] = (t_win + m.window_s, est)
            identified, filled = fill_from_recent(self.locator.plan, identified, self.recent_local, t_win)
            if filled:
                self.get_logger().info(f"window {pass_id}: {', '.join(filled)} from the latest local window")
        result = self.locator.decide(identified, conditions)
        self.windows_done += 1
        sensors = ", ".join(sorted(windows))
        self.last_window = f"{self.unit} {pass_id}: " + (
            "ok" if ok else f"used {sensors}; " + "; ".join(problems)
        )
        if not ok:
            self.last_problem = self.last_window
            self.windows_bad += 1
        t_start = st.t0 + start / st.fs
        t_end = t_start + n / st.fs
        msg = self._ModalEstimates()
        msg.header.stamp = seconds_to_stamp(t_end)
        msg.pass_id = pass_id
        msg.window_start_s, msg.window_end_s = t_start, t_end
        msg.window_ok = ok
        reasons = [*problems, *(["learning baseline"] if result.learning and not problems else [])]
        if result.undecided:
            reasons.append(result.undecided)
            self.undecided += 1
            self._note(f"{self.unit} {pass_id}: {result.undecided}")
        if result.set_aside:
            reasons.append(f"{result.set_aside} set aside: no scour state explains it with the other modes")
            self._note(f"{self.unit} {pass_id}: {reasons[-1]}")
        msg.reason = "; ".join(reasons)
        for e in result.estimates:
            m = self._ModalEstimate()
            m.sensor_id, m.mode = e.sensor, e.mode
            m.frequency_hz, m.damping_ratio, m.quality = e.frequency_hz, e.damping_ratio, e.quality
            m.shift_percent, m.valid = e.shift_percent, e.valid
            m.sigma_hz, m.z = e.sigma_hz, e.z
            msg.estimates.append(m)
        self.publish(self.modes_pub, msg)
        if result.learning and not self.locator.learning():
            self._report_learnt()
        if result.alerting:
            alert = Alert(
                pass_id=pass_id,
                supports=list(result.supports),
                depths_m=dict(result.depths_m),
                depth_sigma_m=dict(result.depth_sigma_m),
                shifts_percent=dict(result.shifts_percent),
                sensors_used=list(result.sensors_used),
                confidence=result.confidence,
                stamp=t_end,
                window_start_s=t_start,
                window_end_s=t_end,
                windows_per_hour={m: round(r, 1) for m, r in self.stream_rates().items()},
                runner_up=list(result.runner_up),
                runner_up_log10_odds=result.log10_odds,
                candidates=[list(c) for c in result.candidates],
                undetermined=result.undetermined,
            )
            out = alert.to_msg(self._ScourAlert, seconds_to_stamp(t_end))
            if self.alert_key is not None:
                out.signer = self.alert_signer
                out.signature = signing.sign(out, self.alert_key, self.alert_signer)
            self.publish(self.alert_pub, out)
            self.alerts += 1
            self.get_logger().warning(alert.text())
        else:
            state = "no scour"
            if result.learning or result.undecided:
                state = "learning baseline" if result.learning else "not decided"
            elif result.alarm and self.locator.alarm_run < self.locator.config.persist:
                # beyond the threshold, not yet persistently
                state = (
                    f"alarm {self.locator.alarm_run} of {self.locator.config.persist} in a row, no alert yet"
                )
            found = sum(1 for e in result.estimates if e.valid)
            detail = f"window from sample {start} at {sensors}; {found}/{len(result.estimates)} modes found"
            self.get_logger().info(
                f"{self.unit} {pass_id}: {state} ({detail}{'; ' + msg.reason if msg.reason else ''})"
            )

    def _publish_bad(
        self, pass_id: int, st: PassState, start: int, n: int, reason: str, quiet: bool = False
    ) -> None:
        """A window not used, and why; ``quiet``: an expected one (a stream's cut window), said
        only on /scour/modes."""
        if not quiet:
            self.last_problem = f"{self.unit} {pass_id}: {reason}"
            self.get_logger().warning(f"{self.unit} {pass_id}: window not used: {reason}")
        msg = self._ModalEstimates()
        t_start = st.t0 + start / st.fs
        msg.header.stamp = seconds_to_stamp(t_start + n / st.fs)
        msg.pass_id = pass_id
        msg.window_start_s, msg.window_end_s = t_start, t_start + n / st.fs
        msg.window_ok = False
        msg.reason = reason
        self.publish(self.modes_pub, msg)
        self.windows_done += 1
        self.windows_bad += 1
        self.last_window = self.last_problem

    def online(self) -> list[str]:
        """Sensors the decisions wait for: all but those found offline or refused (never none)."""
        ok = [s for s in contract.SENSORS if s not in self.untrusted]
        return [s for s in ok if s not in self.offline] or ok or list(contract.SENSORS)

    # -- host identities (--secure) -----------------------------------------------------------
    def on_identity(self, msg: Any) -> None:
        assert self.trust is not None
        s = str(msg.sensor)
        if s not in contract.SENSORS:
            self._note(f"identity for an unknown sensor {s!r} ignored")
            return
        self.identities[s] = msg
        self._judge(s, self.trust.check(msg))

    def _judge(self, s: str, why: str | None) -> None:
        """Accept ``s``'s host (its held blocks are used now) or refuse it (offline, its data of
        unfinished passes dropped, the rest decide)."""
        if why is None:
            if s in self.verified:
                return
            self.verified.add(s)
            if self.untrusted.pop(s, None) is not None:
                self._note(f"{s} trusted again (host {identity.host_of(self.identities[s].certificate_pem)})")
            self.held_since.pop(s, None)
            for m in self.held.pop(s, []):
                self._use_block(m)
            return
        self.verified.discard(s)
        first = s not in self.untrusted
        self.untrusted[s] = why
        self.held.pop(s, None)
        self.held_since.pop(s, None)
        for st in self.passes.values():
            if not st.done:
                st.buffers.pop(s, None)
                st.departures.pop(s, None)
        if first:
            self._note(f"{s} offline (untrusted: {why}); locating with {', '.join(self.online())}")

    def _check_trust(self, now: float) -> None:
        """A changed CRL re-judges every host; a sensor talking without an identity is refused."""
        assert self.trust is not None
        if self.trust.refresh():
            for s, msg in self.identities.items():
                self._judge(s, self.trust.check(msg))
        for s, t in list(self.held_since.items()):
            if s not in self.identities and now - max(t, self._resumed) > NO_IDENTITY_S:
                self._judge(s, f"no host identity announced in {NO_IDENTITY_S:g} s of data")

    def _note(self, text: str) -> None:
        self.notes = [*self.notes[-19:], text]
        self.get_logger().warning(text)

    def on_timer(self) -> None:
        now = time.monotonic()
        if now - self._last_tick > STALL_S:
            # This node was stalled (the decision thread held the interpreter, or the machine is
            # loaded): its inputs have been waiting in the queues, not missing. Silence counts
            # from now, so no sensor is timed out and no pass cut short for the node's own delay.
            self._resumed = now
        self._last_tick = now

        def since(t: float) -> float:
            return now - max(t, self._resumed)

        if self.trust is not None:
            self._check_trust(now)
        # A sensor silent while another one talks is offline; the graph then decides without it.
        talking = [s for s, t in self.last_wall.items() if since(t) < self.offline_after_s]
        if talking:
            first = min(self.first_wall.values())
            for s in contract.SENSORS:
                if s in self.untrusted:
                    continue  # already offline, for a better reason than silence
                heard = s in self.last_wall
                # Never heard: since the first block from anyone, and at least NEVER_HEARD_S (a sensor
                # whose output waits for discovery to match must not be taken for a lost one).
                silent = since(self.last_wall[s]) if heard else since(first)
                limit = self.offline_after_s if heard else max(self.offline_after_s, NEVER_HEARD_S)
                # Silence alone is not loss: while this node is busy deciding a pass, every
                # sensor's blocks wait in its queues, and the first one taken afterwards would make
                # the rest look silent. A heard sensor is lost only once another's data has moved
                # on past its own (by more than OFFLINE_LEAD_S of signal).
                if s not in self.offline and silent > limit and (not heard or self._left_behind(s, talking)):
                    self.offline.add(s)
                    age = f"no data for {silent:.1f} s" if heard else f"no data in {silent:.1f} s since start"
                    self._note(f"{s} offline ({age}); locating with {', '.join(self.online())}")
        # A pass that no block has reached for offline_after_s is over as it stands (its last
        # departure never seen, or its sensors gone): decide it now rather than wait forever.
        for pid, st in list(self.passes.items()):
            if not st.done and st.buffers and since(st.last_wall) > self.offline_after_s:
                self._try_process(pid, st, final=True)
        self._publish_status()

    def _left_behind(self, s: str, talking: list[str]) -> bool:
        """Some talking sensor's data is ahead of ``s``'s by more than OFFLINE_LEAD_S (pass, sample)."""
        if s not in self.newest:
            return True
        ps, ends, fs = self.newest[s]
        for o in talking:
            if o != s and o in self.newest:
                po, endo, _ = self.newest[o]
                lead = endo - ends if po == ps else endo  # into a later pass: its own samples there
                if po >= ps and lead > OFFLINE_LEAD_S * fs:
                    return True
        return False

    def _report_learnt(self) -> None:
        """The baseline is complete: say what it learnt (bands, screened windows, model update)."""
        loc = self.locator
        for key, dropped in loc.screened.items():
            self._note(f"baseline: {key}: {len(dropped)} window(s) dropped, > 5 % from the median")
        if loc.update is not None:
            self.get_logger().info(f"model updated to the baseline: {loc.update.summary()}")
        else:
            self.get_logger().info("baseline learnt; no model update (the design model is used)")
        comp = loc.compensation
        if comp is not None:
            loc.baseline.compensation = comp.to_json()
            self.get_logger().info(f"compensation ({comp.model}) trained: {_fit_text(comp)}")
        if self.save_baseline:
            # A baseline that cannot be saved is said, and the learnt one is used all the same: the
            # window that completed it is still decided (it once failed as "decision failed").
            try:
                Path(self.save_baseline).parent.mkdir(parents=True, exist_ok=True)
                loc.baseline.save(self.save_baseline)
                self.get_logger().info(f"baseline learnt and saved to {self.save_baseline}")
            except OSError as exc:
                self._note(f"baseline learnt but not saved to {self.save_baseline}: {exc}")
        # No warm-up here: the decisions of the passes already queued come first (the curves are
        # built by the first alarm that needs them, a few seconds).

    def _compensation_values(self) -> dict[str, Any]:
        """The compensation on /diagnostics: its training period, fit and residual scatter per mode."""
        comp = self.locator.compensation
        if comp is None:
            return {"compensation": "none"}
        th = self.readings.thermometers
        out: dict[str, Any] = {
            "compensation": comp.model if comp.fitted else f"{comp.model} (training)",
            "compensation_training_windows": len(comp.rows),
            "compensation_skipped_frost": comp.skipped_frost,
            "thermometer_readings": self.readings.received,
            "thermometer_late_readings": self.readings.late,
            "air_c": f"{th.air_c:.2f}" if th.last_time_days is not None else "none",
            "frost_index_cday": f"{th.frost_index_cday:.1f}",
        }
        if comp.fitted:
            summary = comp.summary()
            out["compensation_training_days"] = ",".join(f"{d:.3f}" for d in summary["training_days"])
            for key, h in summary["hinge_lag"].items():
                out[f"compensation_{key}_lags_h"] = ",".join(f"{x:g}" for x in h["lags_h"])
                out[f"compensation_{key}_hinge"] = str(h["hinge"]).lower()
                out[f"compensation_{key}_scatter_hz"] = f"{h['scale_hz']:.3e}"
            pca = summary["pca"]
            if pca is not None:
                out["compensation_pca_explained"] = ",".join(f"{x:.3f}" for x in pca["explained"])
                for mode, scale in zip(pca["modes"], pca["scale_hz"], strict=True):
                    out[f"compensation_pca_{mode}_scatter_hz"] = f"{scale:.3e}"
        return out

    def stream_rates(self) -> dict[str, float]:
        """Used windows per hour of stream so far, per mode (a stream only)."""
        if self.sw is None:
            return {}
        told = self.sw.told_s(self.online()) or 0.0
        return self.sw.per_hour(told)

    def _stream_values(self) -> dict[str, Any]:
        """A stream's windows on /diagnostics: how far the episodes are told, used and cut per mode."""
        if self.sw is None:
            return {}
        told = self.sw.told_s(self.online())
        out: dict[str, Any] = {"stream_told_s": f"{told:.3f}" if told is not None else "none"}
        for m, rate in self.stream_rates().items():
            out[f"windows_per_hour_{m}"] = f"{rate:.1f}"
            out[f"windows_used_{m}"] = self.sw.used[m]
            out[f"windows_cut_{m}"] = self.sw.cut[m]
        return out

    def _model_values(self) -> dict[str, Any]:
        """The updated model on /diagnostics: factors, their σ, residual per mode."""
        u = self.locator.update
        if u is None:
            return {"model": "design" if not self.locator.learning() else "learning"}
        out: dict[str, Any] = {"model": "updated to the baseline"}
        for k, v in u.factors.items():
            out[f"model_{k}"] = f"{v:.4f}"
            out[f"model_{k}_sigma"] = f"{u.sigma.get(k, math.nan):.4f}"
        for m, r in u.residual_percent.items():
            out[f"model_residual_{m}_percent"] = f"{r:+.3f}"
        return out

    def _publish_status(self) -> None:
        now = time.monotonic()
        values: dict[str, Any] = {
            "windows": self.windows_done,
            "windows_with_problems": self.windows_bad,
            "windows_undecided": self.undecided,
            "alerts": self.alerts,
            # Passes reported on /scour/modes (decided or flagged): with "alerts", a listener knows
            # when it holds every alert of the passes it has seen (scourwatch run's monitor).
            "passes_reported": self.published[self.modes_pub.topic_name],
            "baseline": "learning" if self.locator.learning() else "ready",
            "baseline_windows": self.locator.windows_learnt,
            "offline": ",".join(sorted({*self.offline, *self.untrusted})) or "none",
            "alerts_signed_by": self.alert_signer if self.alert_key is not None else "nobody (unsigned)",
            "decisions_pending": self._pending,
            "last_window": self.last_window or "none",
            **self._stream_values(),
            **self._model_values(),
            **self._compensation_values(),
        }
        for s in contract.SENSORS:
            silent = now - self.last_wall[s] if s in self.last_wall else math.inf
            values[f"{s}_blocks"] = self.blocks[s]
            values[f"{s}_blocks_per_s"] = f"{self.rate(s, self.blocks[s]):.1f}"
            values[f"{s}_silent_s"] = f"{silent:.1f}" if math.isfinite(silent) else "never"
            values[f"{s}_last_departure"] = self.last_departure.get(s, "none")
            if self.trust is not None:
                values[f"{s}_host"] = (
                    f"untrusted: {self.untrusted[s]}"
                    if s in self.untrusted
                    else identity.host_of(self.identities[s].certificate_pem)
                    if s in self.verified
                    else "no identity yet"
                )
        if self.notes:
            values["last_note"] = self.notes[-1]
        gone = sorted({*self.offline, *self.untrusted})
        level = 1 if (self.last_problem or gone or self.notes) else 0
        message = (
            f"offline: {', '.join(gone)}"
            if gone
            else self.last_problem or (self.notes[-1] if self.notes else "ok")
        )
        self.publish_diagnostics(level, message, values)

    def on_shutdown(self) -> None:
        self._worker.shutdown(wait=True)  # the decisions already taken get published first
        super().on_shutdown()

    def stats(self) -> dict[str, Any]:
        u = self.locator.update
        return {
            **super().stats(),
            "blocks": dict(self.blocks),
            "windows": self.windows_done,
            "model_update": None if u is None else u.to_json(),
        }


def _fit_text(comp: Compensation) -> str:
    """One line per the log: training period and each mode's scatter and lags."""
    s = comp.summary()
    days = s["training_days"]
    period = f"days {days[0]:.2f}–{days[1]:.2f}" if days else "no days"
    fits = "; ".join(
        f"{k} lags {'+'.join(f'{x:g}' for x in h['lags_h'])} h{' hinge' if h['hinge'] else ''}"
        f" scatter {h['scale_hz']:.2e} Hz"
        for k, h in s["hinge_lag"].items()
        if k.endswith(("/M1", "/M4", "/M5", "/M6"))
    )
    return f"{s['training_windows']} windows, {period} ({s['skipped_frost']} skipped: frost); {fits}"


def main(args: Any = None) -> int:
    return spin_node(LocatorNode, None if args is None else [sys.argv[0], *args], kind="scour_locator")


if __name__ == "__main__":
    sys.exit(main())
