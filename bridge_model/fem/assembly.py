"""Sparse assembly of frame elements and restraint elimination, shared by every model built here."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from bridge_model.fem.elements import frame_global


def assemble_frames(
    xy: NDArray[np.float64],
    connectivity: Sequence[tuple[int, int]],
    EA: Sequence[float],
    EI: Sequence[float],
    rho_A: Sequence[float],
    n_dof: int | None = None,
) -> tuple[sp.coo_matrix, sp.coo_matrix]:
    """Global K and consistent M (3 DOFs per node, optional extra DOFs after them) as COO.

    Duplicate entries are summed when the result is converted to CSR/CSC.
    """
    n_dof = 3 * len(xy) if n_dof is None else n_dof
    n_el = len(connectivity)
    rows = np.empty((n_el, 36), dtype=np.int64)
    cols = np.empty((n_el, 36), dtype=np.int64)
    kv = np.empty((n_el, 36))
    mv = np.empty((n_el, 36))
    for e, (i, j) in enumerate(connectivity):
        k, m = frame_global(EA[e], EI[e], rho_A[e], (xy[i, 0], xy[i, 1]), (xy[j, 0], xy[j, 1]))
        dofs = np.r_[3 * i : 3 * i + 3, 3 * j : 3 * j + 3]
        rows[e] = np.repeat(dofs, 6)
        cols[e] = np.tile(dofs, 6)
        kv[e] = k.ravel()
        mv[e] = m.ravel()
    shape = (n_dof, n_dof)
    K = sp.coo_matrix((kv.ravel(), (rows.ravel(), cols.ravel())), shape=shape)
    M = sp.coo_matrix((mv.ravel(), (rows.ravel(), cols.ravel())), shape=shape)
    return K, M


def keep_dofs(n_dof: int, restrained: Iterable[int]) -> NDArray[np.int64]:
    """The DOF numbers that remain once ``restrained`` are eliminated (sorted)."""
    mask = np.ones(n_dof, dtype=bool)
    mask[list(restrained)] = False
    return np.flatnonzero(mask).astype(np.int64)


def reduce(matrix: sp.spmatrix, keep: NDArray[np.int64]) -> sp.csc_matrix:
    """Eliminate restrained (zero-displacement) DOFs: keep the rows and columns in ``keep``."""
    return sp.csc_matrix(sp.csr_matrix(matrix)[keep][:, keep])
