"""Unit tests of ``scour_ros``."""
