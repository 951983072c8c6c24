"""`scourwatch modes`: the Table 4 report, the JSON object, plots and clear errors for bad input."""

import json
import subprocess
import sys

import pytest

from scourwatch.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "scourwatch", *args], capture_output=True, text=True, timeout=120
    )


def test_table_report(capsys):
    assert main(["modes"]) == 0
    out = capsys.readouterr().out
    assert "Table 4" in out and "Fig. 5" in out
    for title in ("zero scour", "A: 5 m LHS abutment", "B: 5 m pier", "C: 5 m RHS abutment", "D: 5 m all"):
        assert title in out
    largest = float(out.split("largest |error|: ")[1].split(" %")[0])
    assert largest < 0.1
    assert "zero 861/678" in out and "D 801/678" in out


def test_json_is_exactly_one_object():
    r = run("modes", "--scour", "pier=2", "--scour", "lhs=1.5", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)  # raises if anything else is on stdout
    # issue 28 added the bridge's name, the 12 lowest frequencies, local modes and sensitivities
    assert set(data) == {"bridge", "dof_total", "dof_active", "scour", "modes", "dominant",
                         "frequencies_hz", "local", "sensitivity_percent_per_m"}  # fmt: skip
    assert data["scour"] == {"lhs": 1.5, "pier": 2.0, "rhs": 0.0}
    assert data["dof_total"] == 861 - 2 * (3 + 4)
    assert list(data["modes"]) == ["M1", "M2", "M3", "M4", "M5", "M6"]
    assert data["dominant"]["M6"] == "pier"
    # Scour at the pier and LHS abutment softens M1, M4 and M6 but leaves M5 (RHS) alone.
    assert data["modes"]["M4"] < 12.0 and data["modes"]["M6"] < 15.9
    assert data["modes"]["M5"] == pytest.approx(12.5635, abs=0.002)


def test_any_depth_between_spring_pairs(capsys):
    """Issue 12: 1.3 m at the pier (2 pairs gone, the third at 40 % of its stiffness) lies between
    1.0 and 1.5 m in M1 and M6, the modes pier scour moves."""
    out = {}
    for depth in ("1", "1.3", "1.5"):
        assert main(["modes", "--scour", f"pier={depth}", "--json"]) == 0
        out[depth] = json.loads(capsys.readouterr().out)
    assert out["1.3"]["scour"]["pier"] == 1.3 and out["1.3"]["dof_total"] == 861 - 2 * 2
    for m in ("M1", "M6"):
        assert out["1.5"]["modes"][m] < out["1.3"]["modes"][m] < out["1"]["modes"][m]


def test_scour_all_sets_every_support(capsys):
    assert main(["modes", "--scour", "all=5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["dof_total"] == 801
    assert data["modes"]["M1"] == pytest.approx(0.989, rel=1e-3)


def test_plots_written(tmp_path):
    r = run("modes", "--plot", str(tmp_path / "plots"))
    assert r.returncode == 0, r.stderr
    for name in ("mode_shapes.png", "frequency_change.png"):
        png = tmp_path / "plots" / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000


@pytest.mark.parametrize(
    "args,needle",
    [
        (["modes", "--scour", "pier=-1"], "cannot be negative"),
        (["modes", "--scour", "lhs=15"], "must be less than 14.5 m"),
        (["modes", "--scour", "rhs=40"], "must be less than 14.5 m"),
        (["modes", "--scour", "pier=abc"], "is not a number"),
        (["modes", "--scour", "bridge=1"], "unknown support 'bridge'"),
        (["modes", "--scour", "pier"], "expected SUPPORT=DEPTH"),
        (["modes", "--scour", "pier=nan"], "must be finite"),
        (["modes", "--bogus"], "unrecognized arguments"),
        (["frobnicate"], "invalid choice"),
        ([], "required"),
        (["modes", "--config", "/nonexistent/bridge.yaml"], "cannot read bridge config"),
        # Issue 16: a misspelt flag is named, not hidden behind the required one it was meant to be.
        (["run", "--scenaro", "s.yaml"], "unrecognized argument --scenaro (did you mean --scenario?)"),
        (["run", "--scenario", "scenarios/default.yaml", "--replay", "/nope"], "/nope: no such bag folder"),
        (["echo", "/nope"], "/nope: not a topic of the contract"),
    ],
)
def test_bad_arguments_one_line_exit_2(args, needle):
    r = run(*args)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert needle in lines[0]
    assert "Traceback" not in r.stderr


def test_bad_config_file_names_the_field(tmp_path):
    cfg = tmp_path / "bridge.yaml"
    cfg.write_text("soil:\n  k_subgrade: 1.0e7\n  frction: 3\n")
    r = run("modes", "--config", str(cfg))
    assert r.returncode == 2 and "soil.frction: unknown key" in r.stderr
    cfg.write_text("sections:\n  deck:\n    EI: -5\n")
    r = run("modes", "--config", str(cfg))
    assert r.returncode == 2 and "EI" in r.stderr and "positive" in r.stderr
    cfg.write_text("mesh:\n  element_m: 0.4\n")
    r = run("modes", "--config", str(cfg))
    assert r.returncode == 2 and "whole number" in r.stderr
