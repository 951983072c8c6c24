"""Unit tests of ``bridge_model``."""
