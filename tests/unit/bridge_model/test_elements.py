"""Frame element and assembly checks against closed-form beam theory."""

import math

import numpy as np
import pytest
import scipy.linalg

from bridge_model.fem.assembly import assemble_frames, keep_dofs, reduce
from bridge_model.fem.elements import frame_global, frame_mass_local, frame_stiffness_local

EA, EI, RHO_A, L = 5e9, 2e7, 500.0, 12.0


def beam(n_el: int, restrained: list[int], length: float = L):
    """A horizontal beam of n_el equal elements, nodes 0…n_el; returns reduced K, M and kept DOFs."""
    xy = np.column_stack([np.linspace(0, length, n_el + 1), np.zeros(n_el + 1)])
    conn = [(i, i + 1) for i in range(n_el)]
    K, M = assemble_frames(xy, conn, [EA] * n_el, [EI] * n_el, [RHO_A] * n_el)
    keep = keep_dofs(3 * (n_el + 1), restrained)
    return reduce(K, keep).toarray(), reduce(M, keep).toarray(), keep


def bending_frequencies(K, M, n):
    w2 = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[0, n - 1])
    return np.sqrt(w2)


def test_simply_supported_first_three_frequencies():
    n = 100
    K, M, _ = beam(n, restrained=[0, 1, 3 * n + 1])  # pin (ux, uy) at 0, roller (uy) at L
    w = bending_frequencies(K, M, 3)
    exact = [(k * math.pi / L) ** 2 * math.sqrt(EI / RHO_A) for k in (1, 2, 3)]
    np.testing.assert_allclose(w, exact, rtol=1e-3)


def test_cantilever_first_three_frequencies():
    n = 100
    K, M, _ = beam(n, restrained=[0, 1, 2])
    w = bending_frequencies(K, M, 3)
    beta_l = np.array([1.8751040687, 4.6940911330, 7.8547574382])
    exact = beta_l**2 / L**2 * math.sqrt(EI / RHO_A)
    np.testing.assert_allclose(w, exact, rtol=1e-3)


def test_cantilever_tip_deflection_exact():
    n, P = 8, 1.0e4
    K, _, keep = beam(n, restrained=[0, 1, 2])
    f = np.zeros(len(keep))
    tip = int(np.flatnonzero(keep == 3 * n + 1)[0])
    f[tip] = P
    u = np.linalg.solve(K, f)
    assert u[tip] == pytest.approx(P * L**3 / (3 * EI), rel=1e-9)


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 90.0, 137.0])
def test_element_matrices_symmetric_and_rigid_body_free(angle_deg):
    a = math.radians(angle_deg)
    xi, xj = (1.0, -2.0), (1.0 + 0.7 * math.cos(a), -2.0 + 0.7 * math.sin(a))
    k, m = frame_global(EA, EI, RHO_A, xi, xj)
    np.testing.assert_allclose(k, k.T, rtol=0, atol=1e-6 * np.abs(k).max())
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max())
    assert np.all(np.linalg.eigvalsh(m) > 0)
    rigid = [
        np.array([1, 0, 0, 1, 0, 0.0]),  # translation x
        np.array([0, 1, 0, 0, 1, 0.0]),  # translation y
        np.array([-xi[1], xi[0], 1, -xj[1], xj[0], 1.0]),  # small rotation about the origin
    ]
    for r in rigid:
        assert r @ k @ r == pytest.approx(0.0, abs=1e-9 * np.abs(k).max())
    # Exactly three zero-energy modes: the element has no other mechanism.
    ev = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(ev) < 1e-9 * ev.max()) == 3


def test_local_matrices_match_equation_1():
    k = frame_stiffness_local(EA, EI, 2.0)
    assert k[1, 1] == pytest.approx(12 * EI / 8) and k[2, 5] == pytest.approx(2 * EI / 2)
    m = frame_mass_local(RHO_A, 2.0)
    assert m[0, 3] == pytest.approx(RHO_A * 2 / 420 * 70)
    assert m[1, 5] == pytest.approx(-RHO_A * 2 / 420 * 13 * 2)
    # Total translational mass of the element is recovered in each direction.
    assert np.ones(2) @ m[np.ix_([0, 3], [0, 3])] @ np.ones(2) == pytest.approx(RHO_A * 2)
    assert np.ones(2) @ m[np.ix_([1, 4], [1, 4])] @ np.ones(2) == pytest.approx(RHO_A * 2)
