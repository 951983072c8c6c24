"""The σ-scale probe: its population is the study's (correctly located scoured supports), its
coverage |error| ≤ hypot(scale × fit, spread), and a file that is no study is one line, exit 2."""

from __future__ import annotations

import json

from tools.sigma_scale import coverage, errors_and_parts, main


def _outcome(truth, depths, located, supports, est, parts):
    return {
        "truth": truth, "depths_m": depths, "located": located, "supports": supports,
        "depth_estimate_m": est, "depth_sigma_parts_m": parts,
    }  # fmt: skip


RESULTS = {
    "config": {"seed": 1},
    "outcomes": [
        _outcome("lhs", [1.0, 0.0, 0.0], "lhs", ["lhs"], {"lhs": 1.1}, {"lhs": [0.5, 0.0]}),
        _outcome("pier", [0.0, 2.0, 0.0], "pier", ["pier"], {"pier": 1.7}, {"pier": [0.5, 0.2]}),
        _outcome("rhs", [0.0, 0.0, 1.0], "lhs", ["lhs"], {"lhs": 1.0}, {"lhs": [0.1, 0.0]}),  # wrong
        _outcome("none", [0.0, 0.0, 0.0], "none", [], {}, {}),
        _outcome(
            "several",
            [1, 0, 2],
            "several",
            ["lhs", "rhs"],
            {"lhs": 1, "rhs": 2.5},
            {"lhs": [0, 0.1], "rhs": [1, 0]},
        ),
        _outcome(
            "several", [1, 0, 2], "several", ["lhs", "pier"], {"lhs": 1, "pier": 0.1}, {"lhs": [0, 0.1]}
        ),
    ],
}


def test_only_correctly_located_scoured_supports_count():
    rows = errors_and_parts(RESULTS)
    assert [round(e, 9) for e, _, _ in rows] == [0.1, -0.3, 0.0, 0.5]


def test_coverage_counts_errors_within_the_scaled_fit_and_the_spread():
    rows = errors_and_parts(RESULTS)  # |e| 0.1, 0.3, 0, 0.5 against (fit, spread) .5/0, .5/.2, 0/.1, 1/0
    assert coverage(rows, 0.1) == 0.25  # σ 0.05, 0.21, 0.1, 0.1
    assert coverage(rows, 0.3) == 0.5  # σ 0.15, 0.25, 0.1, 0.3
    assert coverage(rows, 0.5) == 1.0  # σ 0.25, 0.32, 0.1, 0.5 (|e| = σ counts, as in the study)


def test_prints_each_seed_and_the_pool(tmp_path, capsys):
    path = tmp_path / "results.json"
    path.write_text(json.dumps(RESULTS))
    assert main([str(path), "--scales", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == ["scale | seed 1 (n=4) | pooled (n=4)", "1 | 100.0 % | 100.0 %"]


def test_a_file_that_is_no_study_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "results.json"
    path.write_text("{}")
    assert main([str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
