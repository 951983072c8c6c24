"""scour-locator: buffers every sensor, takes the free vibration after each departure, tracks M1,
M4, M5, M6 against a baseline and publishes modal estimates and scour-location alerts."""

from __future__ import annotations

import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor

from locator_node.baseline import Baseline
from locator_node.locate import Locator, LocatorConfig
from locator_node.window import SensorBuffer, WindowError
from msgs_schema import contract
from msgs_schema.node_base import ScourNode
from msgs_schema.runtime import seconds_to_stamp, spin_node, stamp_to_seconds
from scour_sim_node.config import BridgeConfig
from scour_sim_node.fem.bridge import assemble
from scour_sim_node.fem.modes import summarise

LOCATION_CODE = {v: k for k, v in contract.LOCATIONS.items()}


@dataclass
class PassState:
    buffers: dict[str, SensorBuffer] = field(default_factory=dict)
    departures: dict[str, tuple[int, int]] = field(default_factory=dict)
    """sensor → (departure sample index, index at which it was detected)."""
    t0: float = 0.0
    """Sim time of the pass's sample 0, s."""
    fs: float = 1000.0
    done: bool = False


class LocatorNode(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_locator")
        d = self.declare_parameter
        d("baseline_passes", 3, ParameterDescriptor(description="healthy passes that make the baseline"))
        d("window_s", 32.0, ParameterDescriptor(description="free vibration taken after each departure, s"))
        d("method", "pencil", ParameterDescriptor(description="pencil (parametric) or fft"))
        d(
            "false_alarm_rate",
            0.001,
            ParameterDescriptor(
                description="target probability that a healthy pass alarms; sets the threshold"
            ),
        )
        d("persist", 1, ParameterDescriptor(description="consecutive alarming passes before an alert"))
        d("baseline_file", "", ParameterDescriptor(description="load the baseline from here if it exists"))
        d("save_baseline_file", "", ParameterDescriptor(description="save the baseline here once learnt"))
        d(
            "departure_grace_s",
            2.0,
            ParameterDescriptor(description="wait this long for the other sensors' departures"),
        )
        p = self.get_parameter
        self.window_s = float(p("window_s").value)
        self.grace_s = float(p("departure_grace_s").value)
        self.save_baseline = str(p("save_baseline_file").value)
        baseline = None
        bfile = str(p("baseline_file").value)
        if bfile and Path(bfile).exists():
            baseline = Baseline.load(bfile)
            self.get_logger().info(f"baseline loaded from {bfile}")
        reference = summarise(assemble(BridgeConfig())).frequencies_hz
        self.locator = Locator(
            reference,
            LocatorConfig(
                baseline_passes=int(p("baseline_passes").value),
                false_alarm_rate=float(p("false_alarm_rate").value),
                persist=int(p("persist").value),
                method=str(p("method").value),
            ),
            baseline,
        )
        from scour_msgs.msg import AccelBlock, Departure, ModalEstimate, ModalEstimates, ScourAlert

        self._ModalEstimate, self._ModalEstimates, self._ScourAlert = (
            ModalEstimate,
            ModalEstimates,
            ScourAlert,
        )
        q = contract.qos_profile
        for s in contract.SENSORS:
            self.create_subscription(
                AccelBlock, contract.sensor(s).name, self.on_block, q(contract.sensor(s).qos)
            )
            self.create_subscription(
                Departure, contract.departure(s).name, self.on_departure, q(contract.departure(s).qos)
            )
        self.modes_pub = self.create_publisher(ModalEstimates, contract.MODES.name, q(contract.MODES.qos))
        self.alert_pub = self.create_publisher(ScourAlert, contract.ALERTS.name, q(contract.ALERTS.qos))
        self.passes: dict[int, PassState] = {}
        self.latest_pass: dict[str, int] = {}
        self.blocks = {s: 0 for s in contract.SENSORS}
        self.windows_done = 0
        self.alerts = 0
        self.last_problem = ""
        self.create_timer(1.0, self.on_timer)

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
        self.received[contract.sensor(s).name] += 1
        st = self._pass(msg.pass_id)
        if st.done:
            return
        if s not in st.buffers:
            st.buffers[s] = SensorBuffer(msg.sample_rate_hz)
            st.fs = msg.sample_rate_hz
            st.t0 = stamp_to_seconds(msg.header.stamp) - int(msg.first_index) / msg.sample_rate_hz
        st.buffers[s].add(int(msg.first_index), np.asarray(msg.accel, dtype=np.float64))
        if msg.departure_index >= 0 and s not in st.departures:
            # In-band: in order with this sensor's samples, so the decision below never races.
            st.departures[s] = (int(msg.departure_index), int(msg.departure_detected_at))
        # Each sensor's stream is in order: once every sensor has sent data of a newer pass, an
        # older pass is complete as it stands (whatever one fast sensor has already moved on to).
        self.latest_pass[s] = max(self.latest_pass.get(s, -1), int(msg.pass_id))
        newest_everywhere = min(self.latest_pass.get(x, -1) for x in contract.SENSORS)
        for pid, old in list(self.passes.items()):
            if pid < newest_everywhere and not old.done:
                self._try_process(pid, old, final=True)
        self._try_process(msg.pass_id, st)

    def on_departure(self, msg: Any) -> None:
        # Decisions use the departures carried in-band on the sensor blocks (on_block); the
        # event topic is counted here for diagnostics only.
        self.received[f"/bridge/sensor/{msg.sensor_id}/departure"] += 1

    # -- processing -----------------------------------------------------------------------
    def _try_process(self, pass_id: int, st: PassState, final: bool = False) -> None:
        if st.done or not st.departures:
            if final and not st.done and not st.departures:
                st.done = True
                self._publish_bad(pass_id, st, 0, 0, "no departure detected by any sensor")
            return
        n = round(self.window_s * st.fs)
        # Departures detected within departure_grace_s of the first detection count. With every
        # sensor's departure in, the decision needs no waiting and no clock: the same data gives
        # the same window, live or replayed at any rate. Only when one is missing does it wait,
        # until every sensor's data is a further second past the grace (a sensor that has not
        # detected by then has missed it).
        first_detected = min(d for _, d in st.departures.values())
        bound = first_detected + round(self.grace_s * st.fs)
        ends = [b.end_index for b in st.buffers.values()] or [0]
        all_in = len(st.departures) == len(contract.SENSORS)
        waited = len(st.buffers) == len(contract.SENSORS) and min(ends) >= bound + round(st.fs)
        if not (all_in or waited or final):
            return
        used = [i for i, d in st.departures.values() if d <= bound]
        start = int(statistics.median(used))
        if not final and (len(st.buffers) < len(contract.SENSORS) or min(ends) < start + n):
            return
        st.done = True
        windows: dict[str, np.ndarray] = {}
        problems: list[str] = []
        for s in contract.SENSORS:
            buf = st.buffers.get(s)
            if buf is None:
                problems.append(f"{s}: no data")
                continue
            problems += [f"{s}: {p}" for p in buf.problems]
            try:
                windows[s] = buf.window(start, n)
            except WindowError as exc:
                problems.append(f"{s}: {exc}")
        ok = not problems
        if not ok and not windows:
            self._publish_bad(pass_id, st, start, n, "; ".join(problems))
            return
        learning_before = self.locator.learning()
        if not ok and learning_before:
            self._publish_bad(pass_id, st, start, n, "; ".join(problems) + " (not used for the baseline)")
            return
        result = self.locator.process(windows, st.fs)
        self.windows_done += 1
        t_start = st.t0 + start / st.fs
        t_end = t_start + n / st.fs
        msg = self._ModalEstimates()
        msg.header.stamp = seconds_to_stamp(t_end)
        msg.pass_id = pass_id
        msg.window_start_s, msg.window_end_s = t_start, t_end
        msg.window_ok = ok
        msg.reason = "; ".join(problems) if problems else ("learning baseline" if result.learning else "")
        for e in result.estimates:
            m = self._ModalEstimate()
            m.sensor_id, m.mode = e.sensor, e.mode
            m.frequency_hz, m.damping_ratio, m.quality = e.frequency_hz, e.damping_ratio, e.quality
            m.shift_percent, m.valid = e.shift_percent, e.valid
            m.sigma_hz, m.z = e.sigma_hz, e.z
            msg.estimates.append(m)
        self.publish(self.modes_pub, msg)
        if result.learning and not self.locator.learning() and self.save_baseline:
            self.locator.baseline.save(self.save_baseline)
            self.get_logger().info(f"baseline learnt and saved to {self.save_baseline}")
        if result.supports:
            alert = self._ScourAlert()
            alert.header.stamp = seconds_to_stamp(t_end)
            alert.pass_id = pass_id
            alert.location = LOCATION_CODE[result.location]
            alert.supports = list(result.supports)
            alert.modes = list(result.shifts_percent)
            alert.shifts_percent = [float(v) for v in result.shifts_percent.values()]
            alert.sensors_used = list(result.sensors_used)
            alert.confidence = result.confidence
            alert.depths_m = [float(result.depths_m[s]) for s in result.supports]
            alert.depth_sigma_m = [float(result.depth_sigma_m[s]) for s in result.supports]
            alert.window_start_s, alert.window_end_s = t_start, t_end
            self.publish(self.alert_pub, alert)
            self.alerts += 1
            shifts = ", ".join(f"{k} {v:+.2f} %" for k, v in result.shifts_percent.items())
            depths = ", ".join(
                f"{s} {result.depths_m[s]:.2f} ± {result.depth_sigma_m[s]:.2f} m" for s in result.supports
            )
            self.get_logger().warning(
                f"pass {pass_id}: SCOUR at {result.location}: {depths} "
                f"(confidence {result.confidence:.3f}; {shifts})"
            )
        else:
            state = "learning baseline" if result.learning else "no scour"
            self.get_logger().info(f"pass {pass_id}: {state}")
        for pid in [k for k in self.passes if k < pass_id - 2]:
            del self.passes[pid]

    def _publish_bad(self, pass_id: int, st: PassState, start: int, n: int, reason: str) -> None:
        self.last_problem = f"pass {pass_id}: {reason}"
        self.get_logger().warning(f"pass {pass_id}: window not used: {reason}")
        msg = self._ModalEstimates()
        t_start = st.t0 + start / st.fs
        msg.header.stamp = seconds_to_stamp(t_start + n / st.fs)
        msg.pass_id = pass_id
        msg.window_start_s, msg.window_end_s = t_start, t_start + n / st.fs
        msg.window_ok = False
        msg.reason = reason
        self.publish(self.modes_pub, msg)
        self.windows_done += 1

    def on_timer(self) -> None:
        values = {
            "windows": self.windows_done,
            "alerts": self.alerts,
            "baseline": "learning" if self.locator.learning() else "ready",
            **{f"blocks_{s}": c for s, c in self.blocks.items()},
        }
        self.publish_diagnostics(1 if self.last_problem else 0, self.last_problem or "ok", values)

    def stats(self) -> dict[str, Any]:
        return {**super().stats(), "blocks": dict(self.blocks), "windows": self.windows_done}


def main(args: Any = None) -> int:
    return spin_node(LocatorNode, args)


if __name__ == "__main__":
    sys.exit(main())
