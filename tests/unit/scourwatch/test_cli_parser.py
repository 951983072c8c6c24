"""The ``scourwatch`` parser is built from names only: every graph run, echo and bag command pays
for building it, and a parser that imported the studies' cores (scipy.stats, the campaign's
simulator) cost each of them ~1.6 s of CPU before anything started (measured 1.9 s → 0.3 s)."""

import subprocess
import sys

from tests.support.paths import ROOT

HEAVY = ("scipy.stats", "scipy.signal", "scourwatch.studies.campaign", "locator_node.locate", "rclpy")


def test_building_the_parser_imports_no_core_of_a_subcommand():
    code = (
        "import importlib, sys; importlib.import_module('scourwatch.cli.main').build_parser(); "
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "", f"imported while building the parser: {r.stdout.strip()}"


def test_the_campaigns_site_choices_are_the_shipped_site_files():
    from scour_sim_node.site import SHIPPED

    assert sorted(SHIPPED) == sorted(p.stem for p in (ROOT / "sites").glob("*.yaml"))
