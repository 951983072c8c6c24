"""rosbag2-compatible MCAP bags: record, replay, inspect, check, recover."""

from scourwatch import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        "BagError": "rosbag2",
        "BagWriter": "rosbag2",
        "BagInfo": "rosbag2",
        "CheckReport": "rosbag2",
        "info": "rosbag2",
        "check": "rosbag2",
        "recover": "rosbag2",
        "decoded": "rosbag2",
        "export_csv": "rosbag2",
        "iter_raw": "rosbag2",
        "Recorder": "recorder",
        "Replayer": "replay",
        "plot_bag": "plots",
        "SchemaError": "schema",
        "full_definition": "schema",
    },
)
