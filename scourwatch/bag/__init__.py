"""rosbag2-compatible MCAP bags: record, replay, inspect, check, recover."""
