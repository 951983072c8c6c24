import os
import tempfile

# DDS never leaves this host, even if a test starts a ROS process (DEVELOPERS.md network rule).
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "91")
os.environ.setdefault("MPLBACKEND", "Agg")
# The local alert-signing key `scourwatch run` makes on first use: the session's own, not the user's.
os.environ.setdefault("SCOURWATCH_KEYS", tempfile.mkdtemp(prefix="scourwatch-keys-"))
# The seed ledger the tools append to: the session's own, never the committed docs/seeds.json.
os.environ["SCOURWATCH_SEED_LEDGER"] = os.path.join(
    tempfile.mkdtemp(prefix="scourwatch-seeds-"), "seeds.json"
)
