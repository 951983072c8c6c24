"""Unit tests of ``msgs_schema``."""
