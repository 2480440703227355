# SPDX-License-Identifier: GPL-2.0-or-later
"""Cell-centred finite-volume grids, linear interpolation between grids, and the
conservative operator of (3.1)/(5.1).

The discrete operator is M = C_liq L diag(gdot): L is the no-flux (Neumann) Laplacian whose
face fluxes are C_liq [(gdot Q)_E - (gdot Q)_P] / dx.  Every column of L sums to zero, so
sum(M Q) = 0 exactly and every scheme built from M conserves mass to round-off.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


def nearest(values, target) -> int:
    """Index of the entry of ``values`` nearest to ``target`` (the first of equals)."""
    return int(np.argmin(np.abs(np.asarray(values) - target)))


def bulk_rows(z, H: float, margin: float) -> np.ndarray:
    """Mask of the heights ``z`` at least ``margin`` from the plate (z = 0) and from the bed
    surface H: the bulk, where the liquid is compared (docs/workflow.md, "Comparisons")."""
    z = np.asarray(z)
    return (z >= margin) & (z <= H - margin)


def centres(n: int, length: float) -> np.ndarray:
    """Centres (i + 1/2) h, h = length / n, of n equal cells on [0, length]."""
    return (np.arange(n) + 0.5) * (length / n)


def interp_matrix(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """(len(dst), len(src)) matrix of 1D linear interpolation from the ascending points ``src``
    to ``dst`` (clamped to the end values outside ``src``; rows sum to 1)."""
    src = np.asarray(src, float)
    dst = np.clip(np.asarray(dst, float), src[0], src[-1])
    j = np.clip(np.searchsorted(src, dst) - 1, 0, src.size - 2) if src.size > 1 else np.zeros(dst.size, int)
    M = np.zeros((dst.size, src.size))
    if src.size == 1:
        M[:, 0] = 1.0
        return M
    w = (dst - src[j]) / (src[j + 1] - src[j])
    rows = np.arange(dst.size)
    M[rows, j] = 1.0 - w
    M[rows, j + 1] += w
    return M


def regrid(F: np.ndarray, x_src, z_src, x_dst, z_dst) -> np.ndarray:
    """Bilinear regridding of F(..., z, x) from the tensor grid (z_src, x_src) to (z_dst, x_dst)
    (separable: Iz F Ix^T, clamped outside the source grid)."""
    Ix = interp_matrix(x_src, x_dst)
    Iz = interp_matrix(z_src, z_dst)
    return np.matmul(np.matmul(Iz, F), Ix.T)          # two GEMMs (a 3-operand einsum is O(n^5))


@dataclass(frozen=True)
class Grid1D:
    """n cells of width h on [0, length]; centres (i + 1/2) h."""
    n: int
    length: float

    def __post_init__(self):
        if int(self.n) != self.n or self.n < 2:
            raise ValueError(f"number of cells must be an integer >= 2, got {self.n}")
        if not (self.length > 0 and np.isfinite(self.length)):
            raise ValueError(f"domain length must be positive, got {self.length}")

    @property
    def h(self) -> float:
        return self.length / self.n

    @property
    def centres(self) -> np.ndarray:
        return centres(self.n, self.length)

    @property
    def faces(self) -> np.ndarray:
        return np.arange(self.n + 1) * self.h


def neumann_laplacian_1d(n: int, h: float) -> sp.csr_matrix:
    """Second difference with no-flux ends (column sums exactly zero), scaled by 1/h^2."""
    main = -2.0 * np.ones(n)
    main[0] = main[-1] = -1.0
    off = np.ones(n - 1)
    return sp.diags([off, main, off], [-1, 0, 1], format="csr") / h ** 2


def operator_1d(gdot: np.ndarray, C_liq: float, h: float) -> sp.csr_matrix:
    """M = C_liq L diag(gdot) on one line (5.1)."""
    n = gdot.size
    return (C_liq * neumann_laplacian_1d(n, h) @ sp.diags(gdot)).tocsr()


def laplacian_2d(nz: int, nx: int, dz: float, dx: float):
    """(Lx, Lz) as sparse matrices acting on Q.ravel() of shape (nz, nx) (row-major)."""
    Lx = sp.kron(sp.identity(nz), neumann_laplacian_1d(nx, dx), format="csr")
    Lz = sp.kron(neumann_laplacian_1d(nz, dz), sp.identity(nx), format="csr")
    return Lx, Lz


def operator_2d(gdot: np.ndarray, C_liq: float, dz: float, dx: float) -> sp.csr_matrix:
    """M = C_liq (Lx + Lz) diag(gdot) for the full model (3.1); gdot of shape (nz, nx)."""
    nz, nx = gdot.shape
    Lx, Lz = laplacian_2d(nz, nx, dz, dx)
    return (C_liq * (Lx + Lz) @ sp.diags(gdot.ravel())).tocsr()


def drift_operator_1d(E_faces: np.ndarray, h: float) -> sp.csr_matrix:
    """First-order upwind FV operator of dQ/dt = -d(E Q)/dx, E given on the n+1 faces.

    No flux through the end faces (E is zeroed there).  Column sums are zero (conservative).
    """
    n = E_faces.size - 1
    E = np.array(E_faces, dtype=float)
    E[0] = E[-1] = 0.0
    Ep, Em = np.maximum(E, 0.0), np.minimum(E, 0.0)
    # flux through interior face f (between cells f-1 and f): Ep Q_{f-1} + Em Q_f
    f = np.arange(1, n)
    left, right = f - 1, f
    rows = np.concatenate([left, right, left, right])
    cols = np.concatenate([left, left, right, right])
    vals = np.concatenate([-Ep[f], Ep[f], -Em[f], Em[f]]) / h
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


def diffusion_operator_1d(s_centres: np.ndarray, s_faces: np.ndarray, h: float) -> sp.csr_matrix:
    """FV operator of dQ/dt = d/dx( s d(s Q)/dx ) (diffusion part of (6.3) written in x).

    s = sqrt(C_liq gdot); face flux s_f [(sQ)_E - (sQ)_P]/h; no flux at the ends.
    """
    n = s_centres.size
    sf = np.asarray(s_faces, dtype=float)[1:-1]  # interior faces
    D = sp.diags(sf)
    # gradient across interior faces: G[f] = ((sQ)_{f+1} - (sQ)_f)/h
    G = sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n)) / h
    return (-(G.T) @ D @ G @ sp.diags(s_centres)).tocsr()
