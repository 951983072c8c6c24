"""Unit tests of ``scour_sim_node``."""
