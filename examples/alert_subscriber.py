"""A minimal rclpy subscriber to scourwatch's alerts: what a bridge owner's own software needs.

    eval "$(scourwatch env)"            # stay on loopback, on the graph's domain
    python examples/alert_subscriber.py [--count N]

The alerts are transient local (latched): subscribe with the same durability and you get every
alert already published, however late you join. Default QoS (volatile) would get nothing.

Every alert is checked before it is believed: it must carry a signature by a trusted signer
(``--trust alert_signers.json``; default this machine's local signer, the one `scourwatch run`
signs with). Anyone on the domain can publish a ScourAlert; an unsigned or wrongly signed one is
printed as UNTRUSTED and never as scour.
"""

from __future__ import annotations

import argparse

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from scour_msgs.msg import ScourAlert

from msgs_schema.signing import check, load_trusted
from scourwatch.security.placement import trusted_signers_file

LOCATIONS = {
    0: "none",
    1: "LHS abutment",
    2: "pier",
    3: "RHS abutment",
    4: "several supports",
    5: "undetermined",
}
ALERTS_QOS = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=0, help="exit after N alerts (0: run until Ctrl-C)")
    parser.add_argument("--trust", help="alert_signers.json (or a host directory holding it)")
    args = parser.parse_args()
    trusted = load_trusted(trusted_signers_file(args.trust))
    rclpy.init()
    node = rclpy.create_node("alert_subscriber")
    seen = 0

    def on_alert(msg: ScourAlert) -> None:
        nonlocal seen
        seen += 1
        verdict = check(msg, trusted)
        if not verdict.trusted:
            print(f"pass {msg.pass_id}: UNTRUSTED alert ignored ({verdict.reason})", flush=True)
            return
        if msg.location == ScourAlert.LOCATION_UNDETERMINED:  # scour, but no support named
            between = " or ".join(msg.candidates)
            print(f"pass {msg.pass_id}: scour, location undetermined between {between}", flush=True)
            return
        depths = ", ".join(f"{s} {d:.2f} m" for s, d in zip(msg.supports, msg.depths_m, strict=True))
        where = LOCATIONS[msg.location]
        rival = "+".join(msg.runner_up) or "none"
        print(
            f"pass {msg.pass_id}: scour at {where} ({depths}), confidence {msg.confidence:.2f},"
            f" runner-up {rival} at log10 odds {msg.runner_up_log10_odds:.1f}",
            flush=True,
        )

    node.create_subscription(ScourAlert, "/scour/alerts", on_alert, ALERTS_QOS)
    try:
        while rclpy.ok() and (args.count == 0 or seen < args.count):
            rclpy.spin_once(node, timeout_sec=0.5)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
