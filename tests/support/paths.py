"""Where things are, for every test wherever its file lives."""

from pathlib import Path

SUPPORT = Path(__file__).resolve().parent
TESTS = SUPPORT.parent
ROOT = TESTS.parent
DATA = TESTS / "data"
SCENARIOS = ROOT / "scenarios"
