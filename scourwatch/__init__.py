"""scourwatch: find where a bridge is losing foundation support to scour."""

__version__ = "0.1.0"
