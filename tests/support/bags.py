"""Reading a bag with the independent reader (rosbags), its own type store built from the bag."""

from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def rosbags_messages(bag: Path) -> list[tuple[str, object]]:
    store = get_typestore(Stores.ROS2_JAZZY)
    out = []
    with Reader(bag) as reader:
        types = {}
        for c in reader.connections:
            if c.msgtype.startswith("scour_msgs/"):
                types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c, _, raw in reader.messages():
            out.append((c.topic, store.deserialize_cdr(raw, c.msgtype)))
    return out
