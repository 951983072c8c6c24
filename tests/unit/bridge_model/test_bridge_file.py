"""Bridge files (SPEC §10): the paper's bridge as a file, any bridge's modes against an independent
dense assembly, and bad files refused in one line naming the field."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import yaml

from bridge_model.bridge_file import bridge_from_dict, load_bridge
from bridge_model.config import BridgeConfig, ConfigError
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise
from bridge_model.fem.support_modes import support_modes
from tests.support.paths import ROOT

BRIDGES = ROOT / "bridges"


def test_the_paper_s_bridge_file_is_the_paper_s_bridge():
    """Same DOF counts and M1–M6 to 1e-9 as the built-in model (Table 4's zero case)."""
    built_in, from_file = assemble(BridgeConfig()), assemble(load_bridge(BRIDGES / "paper.yaml"))
    assert (from_file.dof_total, from_file.dof_active) == (861, 678)
    a, b = summarise(built_in).frequencies_hz, summarise(from_file).frequencies_hz
    assert a.keys() == b.keys() == {"M1", "M2", "M3", "M4", "M5", "M6"}
    for m in a:
        assert b[m] == pytest.approx(a[m], rel=1e-9)
    for state in ({"pier": 2.3}, {"lhs": 5.0, "rhs": 1.25}):
        a = support_modes(BridgeConfig(), state)
        b = support_modes(load_bridge(BRIDGES / "paper.yaml"), state)
        assert list(b.local) == ["lhs", "pier", "rhs"]
        for m in a.modes:
            assert b.modes[m] == pytest.approx(a.modes[m], rel=1e-9)
        assert b.local == {"lhs": b.modes["M4"], "pier": b.modes["M6"], "rhs": b.modes["M5"]}


def test_modes_json_of_the_paper_s_file_equals_the_built_in_one():
    def run(*args: str) -> dict:
        r = subprocess.run([sys.executable, "-m", "scourwatch", "modes", "--json", *args],
                           capture_output=True, text=True, cwd=ROOT, timeout=120)  # fmt: skip
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)

    built_in, from_file = run(), run("--bridge", "bridges/paper.yaml")
    assert (from_file["dof_total"], from_file["dof_active"]) == (861, 678)
    for m, f in built_in["modes"].items():
        assert from_file["modes"][m] == pytest.approx(f, rel=1e-9)
    f = from_file["frequencies_hz"]
    assert len(f) == 12 and f == sorted(f) and f[0] == pytest.approx(built_in["modes"]["M1"], rel=1e-9)
    sens = from_file["sensitivity_percent_per_m"]
    # the paper's Fig. 5: each abutment's scour moves its own local mode most; pier scour moves M1 most
    assert min(sens["lhs"], key=sens["lhs"].get) == "M4" and min(sens["rhs"], key=sens["rhs"].get) == "M5"
    assert min(sens["pier"], key=sens["pier"].get) == "M1" and sens["pier"]["M6"] < -0.1


# --- an independent dense model: numpy + scipy.linalg.eigh, none of the project's FE code -------


def _dense_frequencies(spec: dict, scour: dict[str, float], n: int = 12) -> np.ndarray:
    """The bridge file's model assembled from scratch: Euler–Bernoulli frame elements with
    consistent mass, nodes keyed by their coordinates, a lateral and a vertical API spring at
    every pile node below the head (the layer's soil), the pile toes restrained vertically."""
    h = spec["element_m"]
    E, rho = (float(spec["material"][k]) for k in ("E", "rho"))
    soil0 = {k: float(v) for k, v in spec["soil"].items()}
    supports, spans = spec["supports"], [float(s) for s in spec["spans_m"]]
    level = max(float(s["column_height_m"]) for s in supports)
    nodes: dict[tuple[int, int], int] = {}

    def node(x: float, y: float) -> int:
        return nodes.setdefault((round(x / h), round(y / h)), len(nodes))

    members: list[tuple[int, int, float, float]] = []  # (i, j, EI, rho_A)
    xs = [sum(spans[:k]) for k in range(len(supports))]
    deck = spec["deck"]
    for k in range(round(xs[-1] / h)):
        members.append(
            (node(k * h, level), node((k + 1) * h, level), float(deck["EI"]), float(deck["rho_A"]))
        )
    springs: list[tuple[int, int, float]] = []  # (node, 0 = ux | 1 = uy, N/m)
    toes = []
    for s, x in zip(supports, xs, strict=True):
        head = level - float(s["column_height_m"])
        col, pile = s["column"], s["pile"]
        for k in range(round(float(s["column_height_m"]) / h)):
            members.append(
                (node(x, head + k * h), node(x, head + (k + 1) * h), float(col["EI"]), float(col["rho_A"]))
            )
        length = float(pile["length_m"])
        for k in range(round(length / h)):
            members.append(
                (node(x, head - (k + 1) * h), node(x, head - k * h), float(pile["EI"]), float(pile["rho_A"]))
            )
        own = {**soil0, **{k: float(v) for k, v in (s.get("soil") or {}).items() if k != "layers"}}
        layers = (s.get("soil") or {}).get("layers")
        d = scour.get(s["name"], 0.0)
        for k in range(1, round(length / h) + 1):
            z = k * h
            sl = own
            if layers:
                layer = next(lay for lay in layers if float(lay["to_m"]) >= z - 1e-9)
                sl = {**own, **{kk: float(v) for kk, v in layer.items() if kk != "to_m"}}
            buried = min(max((z - d) / h, 0.0), 1.0)
            if buried <= 0:
                continue
            k_lat = sl["k_subgrade"] * z * h
            k_ver = (sl["K_lateral_earth"] * sl["gamma_eff"] * z * math.tan(math.radians(sl["delta_deg"]))
                     / sl["z_mob_m"] * sl["shaft_perimeter_m"] * h)  # fmt: skip
            springs += [(node(x, head - z), 0, buried * k_lat), (node(x, head - z), 1, buried * k_ver)]
        toes.append(node(x, head - length))

    ndof = 3 * len(nodes)
    K, M = np.zeros((ndof, ndof)), np.zeros((ndof, ndof))
    coords = {v: (kx * h, ky * h) for (kx, ky), v in nodes.items()}
    for i, j, EI, rho_A in members:
        (xi, yi), (xj, yj) = coords[i], coords[j]
        L = math.hypot(xj - xi, yj - yi)
        c, s_ = (xj - xi) / L, (yj - yi) / L
        EA = E * rho_A / rho
        kl = np.zeros((6, 6))
        kl[np.ix_([0, 3], [0, 3])] = EA / L * np.array([[1, -1], [-1, 1]])
        kl[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = EI / L**3 * np.array(
            [[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
             [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])  # fmt: skip
        ml = np.zeros((6, 6))
        ml[np.ix_([0, 3], [0, 3])] = rho_A * L / 6 * np.array([[2, 1], [1, 2]])
        ml[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = rho_A * L / 420 * np.array(
            [[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
             [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])  # fmt: skip
        r = np.array([[c, s_, 0], [-s_, c, 0], [0, 0, 1]])
        T = scipy.linalg.block_diag(r, r)
        dofs = [3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2]
        K[np.ix_(dofs, dofs)] += T.T @ kl @ T
        M[np.ix_(dofs, dofs)] += T.T @ ml @ T
    for nd, direction, k in springs:
        K[3 * nd + direction, 3 * nd + direction] += k
    keep = np.setdiff1d(np.arange(ndof), [3 * t + 1 for t in toes])
    w2 = scipy.linalg.eigh(
        K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True, subset_by_index=[0, n - 1]
    )
    return np.sqrt(w2) / (2 * math.pi)


@pytest.mark.parametrize("scour", [{}, {"p1": 2.0}], ids=["no scour", "2 m at pier 1"])
def test_three_span_frequencies_match_an_independent_dense_assembly(scour):
    spec = yaml.safe_load((BRIDGES / "three_span.yaml").read_text())
    expected = _dense_frequencies(spec, scour)
    got = support_modes(load_bridge(BRIDGES / "three_span.yaml"), scour).frequencies_hz
    np.testing.assert_allclose(got, expected, rtol=1e-6)


def test_every_support_of_the_three_span_bridge_has_a_local_mode_its_own_scour_moves_most():
    r = support_modes(load_bridge(BRIDGES / "three_span.yaml"))
    assert list(r.local) == ["west", "p1", "p2", "east"] and list(r.modes) == [
        "M1",
        "west",
        "p1",
        "p2",
        "east",
    ]
    assert len(set(r.local.values())) == 4
    for support, sens in r.sensitivity_percent_per_m.items():
        own = {m: v for m, v in sens.items() if m != "M1"}
        assert min(own, key=own.get) == support, (support, sens)


# --- bad files -------------------------------------------------------------------------------


def _spec() -> dict:
    return yaml.safe_load((BRIDGES / "three_span.yaml").read_text())


def _bad(edit) -> str:
    spec = _spec()
    edit(spec)
    with pytest.raises(ConfigError) as exc:
        bridge_from_dict(spec)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_bad_bridge_files_are_one_line_naming_the_field():
    assert _bad(lambda s: s["supports"].pop()).startswith("supports: 3 entries for 3 span(s): need 4")
    assert _bad(lambda s: s.update(sensors=[{"name": "S1", "support": "north", "height_m": 0.5}])).startswith(
        "sensors[0].support = 'north': not a support"
    )
    assert _bad(lambda s: s["supports"][2]["pile"].update(length_m=14.7)) == (
        "supports[2].pile.length_m = 14.7: must be a whole number of element_m = 0.5 m elements"
    )
    assert _bad(lambda s: s.update(colour="red")).startswith("colour: unknown key")
    assert (
        _bad(lambda s: s["supports"][1]["column"].update(EI=-5.0))
        == "supports[1].column.EI = -5: must be positive"
    )
    assert _bad(lambda s: s["supports"][1]["soil"]["layers"][0].update(k_subgrade="soft")) == (
        "supports[1].soil.layers[0].k_subgrade = 'soft': must be a number"
    )
    assert _bad(lambda s: s.update(spans_m=[20.0, 30.2, 20.0])).startswith(
        "spans_m[1] = 30.2: must be a whole number"
    )
    assert _bad(lambda s: s["supports"][3].update(name="west")).startswith(
        "supports[3].name = 'west': used twice"
    )
    assert _bad(lambda s: s.update(sensors=[{"name": "S1", "support": "p1", "height_m": 9.5}])).startswith(
        "sensors[0].height_m = 9.5: must be on its column"
    )
    assert _bad(lambda s: s["supports"][0]["soil"].update(k_subgrade=None)).startswith(
        "supports[0].soil.k_subgrade = None: must be a number"
    )


def test_numbers_pyyaml_reads_as_text_are_read_as_meant(tmp_path):
    text = (BRIDGES / "three_span.yaml").read_text().replace("E: 35.0e+9", "E: 35.0e9")
    assert yaml.safe_load(text)["material"]["E"] == "35.0e9"  # PyYAML's YAML 1.1 reading
    (tmp_path / "b.yaml").write_text(text)
    assert load_bridge(tmp_path / "b.yaml").material.E == 35.0e9


def test_the_cli_refuses_a_bad_bridge_file_in_one_line_exit_2(tmp_path):
    spec = _spec()
    spec["supports"][2]["pile"]["length_m"] = 14.7
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(spec))
    r = subprocess.run([sys.executable, "-m", "scourwatch", "modes", "--bridge", str(bad)],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)  # fmt: skip
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == [
        f"scourwatch: error: {bad}: supports[2].pile.length_m = 14.7: "
        "must be a whole number of element_m = 0.5 m elements"
    ]
    missing = Path(tmp_path / "none.yaml")
    r = subprocess.run([sys.executable, "-m", "scourwatch", "modes", "--bridge", str(missing)],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)  # fmt: skip
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "cannot read" in r.stderr


def test_a_sensitivity_follows_one_physical_mode_across_the_step():
    """Identical piers share near-equal modes whose energy labels swap between neighbouring scour
    states; the sensitivity must follow the shape (MAC ≥ 0.9 to the base mode), never jump to
    another mode that took the label."""
    from bridge_model.fem.bridge import assemble
    from bridge_model.fem.modes import solve_modes
    from bridge_model.fem.support_modes import solve_named, tracked

    spec = _spec()
    spec["spans_m"] = [20.0, 25.0, 30.0, 30.0, 25.0, 20.0]
    west, _, pier, east = spec["supports"]
    spec["supports"] = [west, *(dict(pier, name=f"p{i}") for i in range(1, 6)), east]
    config = bridge_from_dict(spec)
    base, named, _ = solve_named(config, {})
    deeper = solve_modes(assemble(config, {"p4": 0.5}), len(base.frequencies_hz))
    mass = assemble(config, {}).M
    for mode, k in tracked(base, named, deeper, mass).items():
        mac = float((base.shapes[:, named[mode]] @ (mass @ deeper.shapes[:, k])) ** 2)
        assert mac >= 0.9, (mode, mac)
        # 0.5 m of scour moves no mode by more than a few per cent: a jump would be a different mode
        f0, f1 = base.frequencies_hz[named[mode]], deeper.frequencies_hz[k]
        assert abs(f1 / f0 - 1) < 0.03, (mode, f0, f1)


def test_modes_with_a_bridge_file_refuses_what_it_cannot_do_in_one_line():
    for args, says in (
        (["--bridge", "bridges/three_span.yaml", "--config", "x.yaml"], "--bridge and --config: give one"),
        (["--bridge", "bridges/three_span.yaml", "--plot", "out"], "--plot: mode-shape plots are drawn"),
        (
            ["--bridge", "bridges/three_span.yaml", "--scour", "lhs=1"],
            "unknown support 'lhs' (choose west, p1",
        ),
        (
            ["--bridge", "bridges/three_span.yaml", "--scour", "p1=14.6"],
            "scour p1 = 14.6 m: must be less than 14.5",
        ),
    ):
        r = subprocess.run([sys.executable, "-m", "scourwatch", "modes", *args],
                           capture_output=True, text=True, cwd=ROOT, timeout=120)  # fmt: skip
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and says in r.stderr, (
            args,
            r.stderr,
        )


def test_every_key_the_reader_accepts_is_documented():
    """docs/bridges.md's key table (KEY_DOCS + the config fields' docstrings) names every key."""
    from bridge_model.bridge_file import KEY_DOCS, PILE_KEYS, SENSOR_KEYS, SUPPORT_KEYS, TOP_KEYS
    from bridge_model.config import Material, Section, Soil
    from tools.docs import bridge_keys_block, field_docs

    assert set(TOP_KEYS) <= set(KEY_DOCS)
    assert {f"supports[k].{k}" for k in SUPPORT_KEYS} <= set(KEY_DOCS)
    assert {f"sensors[i].{k}" for k in SENSOR_KEYS} <= set(KEY_DOCS)
    assert "supports[k].soil.layers" in KEY_DOCS and "length_m" in KEY_DOCS["supports[k].pile"]
    assert set(PILE_KEYS) - {"length_m"} == set(field_docs(Section))
    for cls in (Material, Section, Soil):
        assert set(field_docs(cls)) == set(cls.__dataclass_fields__), cls
    table = bridge_keys_block()
    assert all(f"`{k}`" in table for k in (*KEY_DOCS, *Soil.__dataclass_fields__))
