"""The names every part of the project spells the same way: supports and sensors, in one place."""

from __future__ import annotations

SUPPORTS: tuple[str, ...] = ("lhs", "pier", "rhs")
"""Support names, left to right: LHS abutment, central pier, RHS abutment."""

SUPPORT_TITLES: dict[str, str] = {"lhs": "LHS abutment", "pier": "pier", "rhs": "RHS abutment"}
"""How a person reads each support name."""

SENSOR_NAMES: tuple[str, ...] = ("S1", "S2", "S3", "S4")
"""The network's sensors (SPEC §2): S1 LHS column, S2 pier head, S3 RHS column, S4 pier base."""

LOCATIONS: tuple[str, ...] = ("none", *SUPPORTS, "several")
"""Where scour is: nowhere, one support, or several (a study's truths; ScourAlert.location codes 0–4)."""

ALERT_LOCATIONS: tuple[str, ...] = (*LOCATIONS, "undetermined")
"""What an alert can say: ``LOCATIONS``, or scour whose support the data cannot tell
(ScourAlert.location codes 0–5)."""
