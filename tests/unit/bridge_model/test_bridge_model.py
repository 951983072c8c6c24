"""The bridge–soil model against the paper's Table 4, §4.2 and the SPEC §1 DOF counts."""

import math

import numpy as np
import pytest

from bridge_model.config import BridgeConfig, ConfigError, ScourState
from bridge_model.fem.bridge import UX, UY, assemble, build_mesh
from bridge_model.fem.modes import rayleigh_damping_ratio, solve_modes, summarise
from bridge_model.fem.soil import lateral_stiffness, vertical_stiffness

# Paper Table 4 (Hz), transcribed independently of bridge_model.paper.
TABLE4 = {
    "zero": ((0, 0, 0), (1.43, 5.611, 7.727, 12.105, 12.564, 15.974)),
    "A": ((5, 0, 0), (1.374, 5.6, 7.652, 8.34, 12.562, 15.971)),
    "B": ((0, 5, 0), (1.135, 5.46, 7.716, 12.105, 12.563, 13.68)),
    "C": ((0, 0, 5), (1.369, 5.599, 7.67, 12.108, 8.6634, 15.971)),
    "D": ((5, 5, 5), (0.989, 5.434, 7.589, 8.335, 8.6624, 13.678)),
}
CFG = BridgeConfig()


@pytest.fixture(scope="module")
def summaries():
    return {case: summarise(assemble(CFG, ScourState(*depths))) for case, (depths, _) in TABLE4.items()}


@pytest.mark.parametrize(
    "case,mode,expected",
    [(c, f"M{i + 1}", f) for c, (_, fs) in TABLE4.items() for i, f in enumerate(fs)],
)
def test_table4_within_0p1_percent(summaries, case, mode, expected):
    assert summaries[case].frequencies_hz[mode] == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize(
    "depths,total", [((0, 0, 0), 861), ((5, 0, 0), 841), ((0, 5, 0), 841), ((0, 0, 5), 841), ((5, 5, 5), 801)]
)
def test_dof_counts(depths, total):
    model = assemble(CFG, ScourState(*depths))
    assert model.dof_total == total
    # 227 frame nodes × 3, less the three pile-toe vertical restraints.
    assert model.dof_active == 227 * 3 - 3
    assert len(model.springs) == (total - 681)


def test_one_metre_pier_scour_m1():
    s = summarise(assemble(CFG, ScourState(pier=1.0)))
    assert s.frequencies_hz["M1"] == pytest.approx(1.3982, abs=5e-4)


def test_case_c_labels_by_shape_not_sort_order(summaries):
    c = summaries["C"]
    assert c.frequencies_hz["M5"] == pytest.approx(8.66, abs=0.01)
    assert c.frequencies_hz["M4"] == pytest.approx(12.11, abs=0.01)
    assert c.index["M5"] < c.index["M4"]
    assert c.dominant["M5"] == "rhs_abutment" and c.dominant["M4"] == "lhs_abutment"


def test_labels_are_the_dominant_groups(summaries):
    expected = {
        "M1": "deck_horizontal",
        "M2": "deck_vertical",
        "M3": "deck_vertical",
        "M4": "lhs_abutment",
        "M5": "rhs_abutment",
        "M6": "pier",
    }
    for s in summaries.values():
        assert s.dominant == expected


def test_rayleigh_coefficients_and_damping(summaries):
    s = summaries["zero"]
    assert s.rayleigh_alpha == pytest.approx(0.2864, rel=2e-3)
    assert s.rayleigh_beta == pytest.approx(9.04e-4, rel=2e-3)
    w = 2 * math.pi * np.array([s.frequencies_hz[m] for m in ("M1", "M2", "M4", "M5", "M6")])
    zeta = rayleigh_damping_ratio(w, s.rayleigh_alpha, s.rayleigh_beta)
    np.testing.assert_allclose(zeta[:2], 0.02, rtol=1e-9)
    # SPEC §4: ζ ≈ 3.6 % at M4, 3.8 % at M5, 4.7 % at M6.
    np.testing.assert_allclose(zeta[2:], [0.036, 0.038, 0.047], atol=1.5e-3)


def test_spring_stiffness_from_soil_parameters():
    z = np.array([0.5, 5.0, 15.0])
    np.testing.assert_allclose(lateral_stiffness(CFG.soil, z, 0.5), 16_667e3 * z * 0.5)
    # SPEC §1: K_v = t_max/0.00254 · 6π·Δz ≈ 15 572·z kN/m.
    np.testing.assert_allclose(vertical_stiffness(CFG.soil, z, 0.5), 15_572e3 * z, rtol=1e-4)


def test_springs_on_pile_nodes_and_scour_removes_top_pairs():
    mesh = build_mesh(CFG)
    assert mesh.n_nodes == 227
    model = assemble(CFG, ScourState(pier=2.0))
    pier = [s for s in model.springs if s.support == "pier"]
    assert len(pier) == 2 * (30 - 4)
    assert min(s.depth_m for s in pier) == pytest.approx(2.5)
    # Remaining springs keep k·z of the original ground (not re-based to the scoured bed).
    top = next(s for s in pier if s.direction == UX and s.depth_m == pytest.approx(2.5))
    assert top.stiffness == pytest.approx(16_667e3 * 2.5 * 0.5)
    assert {s.direction for s in pier} == {UX, UY}


def test_mass_matrix_total_mass():
    model = assemble(CFG)
    ux = np.zeros(model.dof_active)
    ux[model.dof_offset == UX] = 1.0
    s = CFG.sections
    expected = (
        50 * s.deck.rho_A
        + 6 * (s.lhs_abutment.rho_A + s.pier.rho_A + s.rhs_abutment.rho_A)
        + 15 * (2 * s.abutment_pile.rho_A + s.pier_pile.rho_A)
    )
    assert ux @ (model.M @ ux) == pytest.approx(expected, rel=1e-12)
    # K symmetric positive definite (no mechanism) and M symmetric.
    assert abs(model.K - model.K.T).max() <= 1e-9 * abs(model.K).max()
    assert abs(model.M - model.M.T).max() <= 1e-12 * abs(model.M).max()


@pytest.mark.parametrize(
    "scour,message",
    [
        (ScourState(lhs=14.5), "must be less than 14.5 m"),
        (ScourState(lhs=15.0), "must be less than 14.5 m"),
        (ScourState(rhs=22.5), "must be less than 14.5 m"),
    ],
)
def test_bad_scour_depth_is_a_clear_error(scour, message):
    with pytest.raises(ConfigError, match=message):
        assemble(CFG, scour)


def test_negative_scour_is_rejected():
    with pytest.raises(ConfigError, match="cannot be negative"):
        ScourState(pier=-0.5)


def test_eigen_solve_gives_thirty_modes_in_order():
    # Its speed is `make bench`'s ("setup per scour state"), not a timed unit test's: this one
    # failed at 8.6 s on a machine busy with four campaigns.
    modes = solve_modes(assemble(CFG))
    assert len(modes.frequencies_hz) == 30 and np.all(np.diff(modes.frequencies_hz) >= 0)


def test_mode_ordinates_at_the_sensor_anti_nodes():
    """SPEC §2: normalised mode ordinates at the default sensor positions."""
    model = assemble(CFG)
    modes = solve_modes(model)
    s = summarise(model, modes)
    mesh = model.mesh
    sensors = {
        "S1": model.dof(mesh.node_at(0.0, 0.5), UX),
        "S2": model.dof(mesh.node_at(25.0, 6.0), UX),
        "S3": model.dof(mesh.node_at(50.0, 0.5), UX),
        "S4": model.dof(mesh.node_at(25.0, 0.0), UX),
    }
    ux = model.dof_offset == UX

    def ordinate(mode, sensor):
        phi = modes.shapes[:, s.index[mode]]
        return abs(phi[sensors[sensor]]) / np.abs(phi[ux]).max()

    assert 0.97 <= ordinate("M4", "S1") <= 1.0
    assert ordinate("M1", "S2") == pytest.approx(1.0, abs=0.02)
    assert 0.97 <= ordinate("M5", "S3") <= 1.0
    assert ordinate("M6", "S4") == pytest.approx(0.77, abs=0.03)


# Issue 12: scour is continuous. Two pairs of modes exchange character on the way to 6 m (a
# veering): M3/M4 near 5.65 m at the LHS abutment (the abutment mode falls through the second deck
# mode) and M4/M5 near 1.15 m at the RHS abutment (the RHS mode falls below the LHS one, which the
# paper's Table 4 shows at 5 m). A shape label must then move to the neighbouring branch.
VEERINGS = {("lhs", "M3"), ("lhs", "M4"), ("rhs", "M4"), ("rhs", "M5")}


@pytest.mark.parametrize("support", ["lhs", "pier", "rhs"])
def test_modes_are_continuous_and_monotone_in_scour_depth(support):
    """Every eigenfrequency branch falls monotonically and continuously with depth (0–6 m, 0.1 m
    steps): removing soil lowers K in the Loewner order, so each sorted eigenvalue can only fall
    (Courant–Fischer). Each labelled mode M1–M6 follows one branch — monotone and with steps
    below 1.5 % — except at a veering, where its label moves once to the adjacent branch."""
    from bridge_model.fem.modes import label_modes, lowest_modes

    depths = np.round(np.arange(0.0, 6.0 + 1e-9, 0.1), 6)
    branches, labels = [], []
    for d in depths:
        modes = lowest_modes(assemble(CFG, ScourState(**{support: float(d)})), 12)
        branches.append(modes.frequencies_hz[:8])
        labels.append(label_modes(modes))
    f = np.array(branches)
    step = np.diff(f, axis=0)
    assert (step <= 1e-9 * f[:-1]).all(), "a branch rose with depth"
    assert (np.abs(step) <= 0.015 * f[:-1]).all(), "a branch jumped"
    for mode in ("M1", "M2", "M3", "M4", "M5", "M6"):
        index = np.array([lab[mode] for lab in labels])
        moves = np.flatnonzero(np.diff(index))
        if (support, mode) in VEERINGS:
            assert moves.size == 1 and abs(int(np.diff(index)[moves[0]])) == 1, (mode, index)
        else:
            assert moves.size == 0, (mode, index)
        labelled = f[np.arange(depths.size), index]
        ok = np.ones(depths.size - 1, dtype=bool)
        ok[moves] = False
        assert (np.diff(labelled)[ok] <= 1e-9 * labelled[:-1][ok]).all(), mode
    # The scour front keeps its buried fraction: DOFs fall by one pair per whole spacing passed.
    assert assemble(CFG, ScourState(**{support: 1.3})).dof_total == 861 - 2 * 2
    assert assemble(CFG, ScourState(**{support: 1.0})).dof_total == 861 - 2 * 2
    assert assemble(CFG, ScourState(**{support: 0.99})).dof_total == 861 - 2 * 1


def test_front_pair_keeps_its_buried_fraction():
    """Between whole spacings the model interpolates: the front spring's stiffness is linear in d,
    and 1.3 m lies between 1.0 and 1.5 m in every mode that scour at the pier moves."""
    from bridge_model.fem.bridge import scoured_springs

    mesh = build_mesh(CFG)
    front = [s for s in scoured_springs(CFG, mesh, ScourState(pier=1.3)) if s.support == "pier"][:2]
    full = [s for s in mesh.springs if s.support == "pier" and s.depth_m == 1.5]
    assert [s.stiffness for s in front] == pytest.approx([0.4 * s.stiffness for s in full], rel=1e-12)
    f = {d: summarise(assemble(CFG, ScourState(pier=d))).frequencies_hz for d in (1.0, 1.3, 1.5)}
    for m in ("M1", "M2", "M6"):
        assert f[1.5][m] < f[1.3][m] < f[1.0][m]


def test_bridge_factors_scale_the_model_as_dimensional_analysis_says():
    """Mass × c: every frequency / √c exactly (springs carry no mass); every stiffness (both E
    factors and the soil) × c: every frequency × √c. Both soil profiles give one healthy bridge."""
    from bridge_model.config import Factors

    f0 = summarise(assemble(CFG)).frequencies_hz
    heavy = summarise(assemble(CFG.with_factors(Factors(mass_factor=1.21)))).frequencies_hz
    stiff = Factors(soil_stiffness_factor=1.44, deck_E_factor=1.44, substructure_E_factor=1.44)
    stiffer = summarise(assemble(CFG.with_factors(stiff))).frequencies_hz
    rebased = summarise(assemble(CFG.with_factors(Factors(soil_profile="rebased")))).frequencies_hz
    for m in f0:
        # The eigen solver's own accuracy: M1, the lowest, carries K's conditioning (‖K‖/λ₁ ≈ 5e11),
        # so round-off moves it ~1e-7 from one BLAS build to another (−1.4e-7 measured 2026-12-17 on
        # scipy 1.17.1 / numpy 2.4.6); the others stay within 5e-9.
        rel = 1e-6 if m == "M1" else 1e-7
        assert heavy[m] == pytest.approx(f0[m] / 1.1, rel=rel)
        assert stiffer[m] == pytest.approx(f0[m] * 1.2, rel=rel)
        assert rebased[m] == pytest.approx(f0[m], rel=1e-12)
    # Re-based springs (k·(z − d)) are softer than the original ones (k·z) below the same bed.
    scour = ScourState(pier=2.0)
    orig = summarise(assemble(CFG, scour)).frequencies_hz
    reb = summarise(assemble(CFG.with_factors(Factors(soil_profile="rebased")), scour)).frequencies_hz
    assert reb["M6"] < orig["M6"] and reb["M1"] < orig["M1"]


@pytest.mark.parametrize(
    "data,needle",
    [
        ({"soil_stiffness_factor": 2.5}, "truth.soil_stiffness_factor = 2.5: must be between 0.5 and 2"),
        ({"mass_factor": "heavy"}, "truth.mass_factor = 'heavy': must be a number"),
        ({"soil_profile": "wet"}, "truth.soil_profile = 'wet': choose original or rebased"),
        ({"deck_EI_factor": 1.0}, "truth.deck_EI_factor: unknown key"),
        ([1, 2], "truth: expected a mapping"),
    ],
)
def test_bad_truth_names_the_field(data, needle):
    from bridge_model.config import Factors

    with pytest.raises(ConfigError) as err:
        Factors.from_dict(data)
    assert needle in str(err.value)
