# SPDX-License-Identifier: GPL-2.0-or-later
"""Conservative finite-volume operators beyond the paper's model (3.1), on the (nz, nx) cells of
continuum.grid (Q.ravel() row-major, z the slow index), and their time integration.

- depth_operator: div(c(z) grad(gdot Q)), the model (3.1) with a migration coefficient that
  depends on the height (C_liq(z) = C_1 c(z));
- gravity_operator: d(u Q)/dz, a downward drift of the liquid at speed u (upwind).

Both have no flux through any boundary (plate, surface, slit, side wall): every column sums to
zero, so sum(M Q) = 0 and the total liquid is conserved to round-off.  Units as the package
(docs/model.md §2): lengths in d_p, time in 1/gdot_c^s, u in d_p gdot_c^s.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def face_gradient(n: int, h: float) -> sp.csr_matrix:
    """(n-1, n) differences across the n-1 interior faces of n cells of width h, divided by h."""
    return sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n), format="csr") / h


def depth_operator(gdot: np.ndarray, c_rows: np.ndarray, dz: float, dx: float) -> sp.csr_matrix:
    """M Q = div(c(z) grad(gdot Q)) on (nz, nx) cells of size dz x dx, no flux anywhere.

    gdot: (nz, nx) shear rate at the cell centres; c_rows: (nz,) coefficient at the row centres
    (arithmetic means of neighbouring rows on the z faces).  With c = 1 it is the operator of
    (3.1) at C_liq = 1 (continuum.grid.operator_2d).  Column sums are zero (conservative).
    """
    nz, nx = gdot.shape
    Gx, Gz = face_gradient(nx, dx), face_gradient(nz, dz)
    Lx = sp.kron(sp.diags(c_rows), -(Gx.T @ Gx), format="csr")
    cf = 0.5 * (c_rows[1:] + c_rows[:-1])
    Lz = sp.kron(-(Gz.T @ sp.diags(cf) @ Gz), sp.identity(nx), format="csr")
    return ((Lx + Lz) @ sp.diags(gdot.ravel())).tocsr()


def gravity_operator(nz: int, nx: int, dz: float, u: float) -> sp.csr_matrix:
    """M Q = d(u Q)/dz for a downward speed u >= 0 on (nz, nx) cells of height dz.

    First-order upwind: through each interior z face flows -u Q of the cell above it; nothing
    flows through the plate (row 0 keeps what it receives) or the surface.  Column sums are zero.
    """
    diag = np.full(nz, -u / dz)
    diag[0] = 0.0
    Mz = sp.diags([diag, np.full(nz - 1, u / dz)], [0, 1], format="csr")
    return sp.kron(Mz, sp.identity(nx), format="csr")


def integrate(M: sp.spmatrix, Q_init: np.ndarray, times, rtol: float = 1e-4) -> tuple[np.ndarray, dict]:
    """dQ/dt = M Q from Q_init (any shape, raveled row-major) with the adaptive TR-BDF2 scheme
    (continuum.schemes.trbdf2_integrate) at relative tolerance ``rtol``.

    Returns Q at ``times`` with shape (len(times), *Q_init.shape) and {"steps": accepted steps,
    "warnings": the scheme's warnings (list of str, empty when none)}.
    """
    from continuum.schemes import trbdf2_integrate

    Q, it = trbdf2_integrate(M, Q_init.ravel(), times, rtol=rtol)
    return np.asarray(Q).reshape((len(times),) + Q_init.shape), {"steps": it.steps, "warnings": list(it.warnings)}
