"""The topic contract: every topic's name, type and QoS, shared by every node and the recorder.

Pure Python, no rclpy: ``message_type`` imports a message class only when called, and the edge
(``scour_ros.runtime.qos_profile``) turns a ``Qos`` into rclpy's profile, so the contract can be
read and tested without DDS.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from bridge_model.names import ALERT_LOCATIONS as LOCATION_NAMES
from bridge_model.names import SENSOR_NAMES

SENSORS: tuple[str, ...] = SENSOR_NAMES
AXLE_DETECTOR = "AX"
"""The axle detector's id: its departures go on ``departure(AXLE_DETECTOR)`` (off by default)."""


@dataclass(frozen=True)
class Qos:
    reliability: str  # "reliable" | "best_effort"
    durability: str  # "volatile" | "transient_local"
    depth: int


BLOCKS = Qos("reliable", "volatile", 5000)
"""Sample blocks: reliable keep-last 5000 (SPEC §5 measured keep-last 1000 lossless to ~2k msg/s;
keep-all fails under load). 5000 lets a replay at 10× a recording's pace burst without loss."""
LATCHED = Qos("reliable", "transient_local", 100)
"""Events a late subscriber must still get: departures, alerts, ground truth."""
CLOCK = Qos("reliable", "volatile", BLOCKS.depth)
"""/clock is published reliable (SPEC §6 proposed best effort): a reliable writer still serves
best-effort readers, and the recorder then gets every tick (published = recorded). One tick per
block, so it needs the blocks' depth: at 100 a recorder busy with four raw topics fell >100 ticks
behind on a loaded CI machine and lost 14 of 884."""
DEFAULT = Qos("reliable", "volatile", 10)


@dataclass(frozen=True)
class Topic:
    name: str
    type: str
    """ROS type name, 'pkg/msg/Type'."""
    qos: Qos
    doc: str
    recorded: bool = True
    """False for control traffic the recorder leaves out (the flow reports)."""
    rate: str = ""
    """How often it is published, for people (the README's topic table)."""


BLOCK_RATE = "one per block: 4 per sim second (1 kHz, 250 samples)"


def raw(sensor: str) -> Topic:
    return Topic(
        f"/bridge/raw/{sensor}",
        "scour_msgs/msg/AccelBlock",
        BLOCKS,
        "sim → sensor node, noiseless",
        rate=BLOCK_RATE,
    )


def sensor(sensor: str) -> Topic:
    return Topic(
        f"/bridge/sensor/{sensor}",
        "scour_msgs/msg/AccelBlock",
        BLOCKS,
        "sensor node → locator, noisy",
        rate=BLOCK_RATE,
    )


def departure(sensor: str) -> Topic:
    return Topic(
        f"/bridge/sensor/{sensor}/departure",
        "scour_msgs/msg/Departure",
        LATCHED,
        "axle detector node → locator (when enabled)" if sensor == AXLE_DETECTOR else "sensor node → locator",
        rate="one per detected departure",
    )


def episodes(sensor: str) -> Topic:
    return Topic(
        f"/bridge/sensor/{sensor}/episodes",
        "scour_msgs/msg/Episodes",
        BLOCKS,
        "sensor node → locator (traffic streams): its loud episodes, and how far they are all told",
        rate="one per block (traffic streams only)",
    )


STREAM_PASS_ID = 0
"""AccelBlock.pass_id throughout a traffic stream: one stream, no pass boundaries."""


AXLE_ENTRY, AXLE_EXIT = 0, 1
"""AxleCrossing.end: the strip at the deck's entry end, or at its exit end."""
AXLE_CROSSINGS = Topic(
    "/bridge/raw/axles",
    "scour_msgs/msg/AxleCrossing",
    LATCHED,
    "sim → axle detector node: every axle over the strips at the deck ends (when enabled)",
    rate="4 per pass (2 axles × 2 ends)",
)
"""What the strips at the deck ends feel: the world's input to the axle detector, as raw accelerations
are the accelerometers'. Latched, so a detector that starts late still counts the first pass."""

CLOCK_TOPIC = Topic("/clock", "rosgraph_msgs/msg/Clock", CLOCK, "sim → all", rate="one per block")
TRUTH = Topic(
    "/bridge/truth/pass",
    "scour_msgs/msg/PassTruth",
    LATCHED,
    "sim → recorder and tests only",
    rate="one per pass",
)
BRIDGE_TRUTH = Topic(
    "/bridge/truth/bridge",
    "scour_msgs/msg/BridgeTruth",
    LATCHED,
    "sim → recorder and tests only",
    rate="once per run",
)
"""The world's bridge against the design model (a scenario's ``truth:``); the locator never reads it."""
VEHICLE_TRUTH = Topic(
    "/bridge/truth/vehicles",
    "scour_msgs/msg/PassTruth",
    LATCHED,
    "sim → recorder and tests only (traffic streams)",
    rate="one per vehicle, as it leaves the deck",
)
"""A traffic stream's truth: per vehicle (pass_id = its index in the stream, header.frame_id = its
type), its speed, the scour in force, when its front axle entered and its last left the deck (s
of the stream). Latched 100 deep; the bag keeps them all."""

THERMOMETERS: tuple[str, ...] = ("air", "deck")
"""The bridge's thermometers: the air at the bridge and the deck's concrete (its soffit)."""
READINGS = Qos("reliable", "transient_local", 5000)
"""A site scenario publishes a day of readings between two passes in a burst (144 at 10 minutes);
latched 5000 deep (35 days at 10 minutes), so a restarted locator gets back the record its lagged
temperatures and frost index are made from."""


def temperature(thermometer: str) -> Topic:
    """One thermometer's readings (sensor_msgs/Temperature, °C, stamped in sim time; variance =
    noise² + resolution²/12)."""
    return Topic(
        f"/bridge/temperature/{thermometer}",
        "sensor_msgs/msg/Temperature",
        READINGS,
        "sim → locator (site scenarios): the thermometer at the bridge",
        rate="one per thermometer interval of sim time (10 min), site scenarios only",
    )


MODES = Topic(
    "/scour/modes",
    "scour_msgs/msg/ModalEstimates",
    LATCHED,
    "locator → users",
    rate="one per pass (its window's estimates)",
)
"""Latched (the last 100): a user, or the launcher's monitor, whose reader matches the locator
late still hears every window (CI: a run that waited out its timeout for a pass whose estimates
went out before its monitor had matched)."""
ALERTS = Topic(
    "/scour/alerts",
    "scour_msgs/msg/ScourAlert",
    LATCHED,
    "locator → users: the supports named (at odds ≥ 10:1 against the runner-up), or scour with its"
    " location undetermined between candidates",
    rate="one per alarming pass",
)
IDENTITY = Topic(
    "/scour/identity",
    "scour_msgs/msg/HostIdentity",
    LATCHED,
    "sensor node → locator (--secure): its host certificate, signed by the host's key",
    rate="once per sensor node life (--secure runs only)",
)
"""Latched: a locator that starts, or restarts, late still checks every sensor's host against
the CA and the CRL (msgs_schema.identity)."""
DIAGNOSTICS = Topic(
    "/diagnostics",
    "diagnostic_msgs/msg/DiagnosticArray",
    LATCHED,
    "every node",
    rate="about 1 per s per node",
)
"""Latched: a node's first status goes out ~1 s after start, which can beat the discovery match
with the recorder (seen: the locator's first status missing from the bag, 1 run in 8)."""

FLOW = Topic(
    "/bridge/flow",
    "diagnostic_msgs/msg/DiagnosticArray",
    Qos("reliable", "volatile", 100),
    "every consumer of sample blocks → sim and replay: blocks taken per topic (back-pressure)",
    recorded=False,
    rate="every 25 blocks taken, and 1 per s",
)
"""Each status: name = the node, hardware_id = its life (restart count), values = topic → blocks
taken (``scour_ros.flow``). Not recorded: control traffic, and the recorder reports too."""


def unrecorded_topics() -> set[str]:
    """Topics the recorder leaves out (so a bag's completeness is judged without them)."""
    return {t.name for t in all_topics() if not t.recorded}


LOCATIONS: dict[int, str] = dict(enumerate(LOCATION_NAMES))
"""ScourAlert.location codes → names (the constants LOCATION_* of scour_msgs/ScourAlert)."""


def all_topics(sensors: tuple[str, ...] = SENSORS) -> list[Topic]:
    out = [CLOCK_TOPIC, TRUTH, BRIDGE_TRUTH, VEHICLE_TRUTH, MODES, ALERTS, IDENTITY, DIAGNOSTICS, FLOW]
    for s in sensors:
        out += [raw(s), sensor(s), departure(s), episodes(s)]
    return [*out, AXLE_CROSSINGS, departure(AXLE_DETECTOR), *(temperature(t) for t in THERMOMETERS)]


def message_type(type_name: str) -> Any:
    """The Python class of a ROS type name such as 'scour_msgs/msg/AccelBlock'."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


EXIT_GRAPH_INCOMPLETE = 75
"""A producer's exit status when its readers never all appeared and it had published nothing
(EX_TEMPFAIL): the launcher may start it again, which renews every DDS link to it (under TLS a
link between two participants was seen, about once in 20 start-ups, never to complete)."""
