"""Issue 18 under load: sixty healthy passes with the sim asked for 1000× real time. Back-pressure
holds it to what the graph takes: every window is used and no block is lost (marked ``load``;
``make test-load``, run by .ci/run)."""

import json

import pytest

from tests.support.graph import DATA, run

pytestmark = pytest.mark.load


def test_sixty_passes_at_1000x_use_every_window_and_lose_no_block(tmp_path):
    r, alerts = run(
        tmp_path, "graph_healthy60.yaml", "--params", str(DATA / "params_rtf1000.yaml"), timeout=900
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert alerts == []
    assert "60/60 passes processed, 0 alert(s)" in r.stdout and "windows not used" not in r.stdout
    stats = {p.stem: json.loads(p.read_text()) for p in (tmp_path / "stats").glob("*.json")}
    sim = stats["scour_sim"]["published"]
    for s in ("S1", "S2", "S3", "S4"):
        n = sim[f"/bridge/raw/{s}"]
        assert n > 60 * 150  # ≥ 150 blocks a pass
        assert stats[f"scour_sensor_{s}"]["received"][f"/bridge/raw/{s}"] == n
        assert stats[f"scour_sensor_{s}"]["published"][f"/bridge/sensor/{s}"] == n
        assert stats["scour_locator"]["received"][f"/bridge/sensor/{s}"] == n
