"""Unit tests of ``sensor_nodes``."""
