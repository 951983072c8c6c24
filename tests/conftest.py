import os
import tempfile

# DDS never leaves this host, even if a test starts a ROS process (DEVELOPERS.md network rule).
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "91")
os.environ.setdefault("MPLBACKEND", "Agg")
# The local alert-signing key `scourwatch run` makes on first use: the session's own, not the user's.
os.environ.setdefault("SCOURWATCH_KEYS", tempfile.mkdtemp(prefix="scourwatch-keys-"))
