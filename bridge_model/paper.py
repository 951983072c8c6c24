"""Reference values transcribed from the paper (Table 4, §4.2) and the scour cases A–D (Table 3)."""

from __future__ import annotations

from bridge_model.config import ScourState

MODE_NAMES: tuple[str, ...] = ("M1", "M2", "M3", "M4", "M5", "M6")

CASES: dict[str, tuple[str, ScourState]] = {
    "zero": ("zero scour", ScourState()),
    "A": ("A: 5 m LHS abutment", ScourState(lhs=5.0)),
    "B": ("B: 5 m pier", ScourState(pier=5.0)),
    "C": ("C: 5 m RHS abutment", ScourState(rhs=5.0)),
    "D": ("D: 5 m all", ScourState(lhs=5.0, pier=5.0, rhs=5.0)),
}
"""Case key → (title, scour state), in the order of the paper's Table 4."""

TABLE4_HZ: dict[str, tuple[float, ...]] = {
    "zero": (1.43, 5.611, 7.727, 12.105, 12.564, 15.974),
    "A": (1.374, 5.6, 7.652, 8.34, 12.562, 15.971),
    "B": (1.135, 5.46, 7.716, 12.105, 12.563, 13.68),
    "C": (1.369, 5.599, 7.67, 12.108, 8.6634, 15.971),
    "D": (0.989, 5.434, 7.589, 8.335, 8.6624, 13.678),
}
"""Paper Table 4: modal frequencies M1…M6 (Hz) per case."""

M1_PIER_1M_HZ = 1.3982
"""Paper §4.2: 1 m pier scour lowers M1 from 1.43 to 1.3982 Hz."""
