"""`scourwatch study`: the smoke run writes its report; the Dask runner gives the local runner's results."""

import json
import subprocess
import sys

import numpy as np
import pytest

from scourwatch.studies.decisions import decide
from scourwatch.studies.stats import summary
from scourwatch.studies.study import StudyConfig, dask_runner, draw_jobs, local_runner, run_study


def test_draws_are_seeded_and_cover_the_grid():
    a, b = draw_jobs(StudyConfig(passes=200, seed=3)), draw_jobs(StudyConfig(passes=200, seed=3))
    assert a == b and a != draw_jobs(StudyConfig(passes=200, seed=4))
    test = [j for j in a if j.role == "test"]
    assert {j.location for j in test} == {"none", "lhs", "pier", "rhs", "several"}
    assert {max(j.depths_m) for j in test} == {0.0, 0.5, 1.0, 2.0, 5.0}
    assert all(30 <= j.speed_kmh <= 100 and 5 <= j.snr <= 20 and 0.8 <= j.mass_factor <= 1.2 for j in test)
    assert all(j.location == "none" for j in a if j.role == "baseline")


def test_study_cli_smoke_writes_report(tmp_path):
    out = tmp_path / "study"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "scourwatch.cli",
            "study",
            "--passes",
            "8",
            "--baseline-passes",
            "6",
            "--seed",
            "5",
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-fig13",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    for heading in ("## Targets", "## Location per depth", "## Identification", "Confusion matrix"):
        assert heading in report
    for png in ("confusion.png", "detection.png", "depth.png", "scatter.png"):
        assert (out / png).stat().st_size > 1000
    data = json.loads((out / "results.json").read_text())
    assert data["summary"]["test_passes"] == 8 and data["summary"]["errors"] == 0
    assert set(data["scatter_percent"]["M1@S2"]) >= {"pencil", "fft", "ssi"}


def test_study_cli_rejects_bad_arguments(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "scourwatch.cli", "study", "--passes", "0", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--passes" in r.stderr and "Traceback" not in r.stderr


def test_dask_local_cluster_gives_the_local_results():
    distributed = pytest.importorskip("distributed")
    config = StudyConfig(passes=3, baseline_passes=3, seed=9, ssi=False)
    local = run_study(config, local_runner(2), progress=False)  # fresh worker processes, as on Dask
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        remote = run_study(config, dask_runner(cluster.scheduler_address), progress=False)
    assert [r.job for r in remote] == [r.job for r in local]
    # Estimates equal to 1e-6: forked local workers inherit this process's cached modal basis,
    # whose multi-threaded eigen-solve rounds differently (1e-8) from a fresh Dask worker's.
    for a, b in zip(remote, local, strict=True):
        for method in b.estimates:
            for x, y in zip(a.estimates[method], b.estimates[method], strict=True):
                assert (x is None) == (y is None)
                if x is not None:
                    np.testing.assert_allclose(
                        [x.frequency_hz, x.damping_ratio],
                        [y.frequency_hz, y.damping_ratio],
                        rtol=1e-6,
                        equal_nan=True,
                    )
                    np.testing.assert_allclose(
                        [x.quality, x.sigma_hz], [y.quality, y.sigma_hz], rtol=1e-4, equal_nan=True
                    )
    a, b = decide(remote, config), decide(local, config)
    assert [(o.location, o.supports) for o in a] == [(o.location, o.supports) for o in b]
    assert summary(a)["located"] == summary(b)["located"]
