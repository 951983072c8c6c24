"""Unit tests of ``scourwatch``."""
