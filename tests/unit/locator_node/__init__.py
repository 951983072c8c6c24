"""Unit tests of ``locator_node``."""
