"""The topic contract (names, types, QoS) shared by every node and the recorder."""
