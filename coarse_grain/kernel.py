# SPDX-License-Identifier: GPL-2.0-or-later
"""Gaussian coarse-graining kernel on the (x, z) grid, separable and vectorised.

Each point i (a particle centre or a Gauss-Legendre point of a liquid bridge) carries
quantities m_i (liquid volume, mass, momentum, ...).  Its kernel is the product of two 1D
Gaussians of standard deviation w, averaged over the periodic y length (docs/model.md §4):

    F(x, z) = sum_i m_i gx_i(x) gz_i(z) / L_y,

sampled at the cell centres and cut at |r| > cut * w (default 3 w).

Per point and per axis the sampled weights are normalised to sum to one (so the mass cut
off beyond the cut radius is given back to the kernel).  Wall treatment at the edges of a
non-periodic axis (exact conservation either way: sum(F) * cell_volume = sum(m) to
round-off for every point whose centre is in the domain):
  "mirror" (default): the kernel mass that falls outside is reflected back in about the
      domain edge (cell i < 0 -> -1 - i).  A medium that is uniform up to the edge stays
      uniform up to the edge; only cells within cut * w of the edge are touched.
  "renormalise": the weights of each point are renormalised over its in-domain cells only;
      the kernel of a point near the edge is narrower, which changes fields up to
      2 cut w from the edge.
Periodic axes wrap.

Cost: points are sorted by x and taken in blocks (<= 1024 points, <= half a stencil of x
cells); per block the x weights live on the block's own columns (reach of its points), the
z weights densely on the nz rows (plus mirror / periodic images near the z edges), and the
2D sum is the matrix product Wz^T diag(m) Wx (BLAS); no Python loop over points.
"""
from __future__ import annotations

import math

import numpy as np

from coarse_grain.grid import Grid

DEFAULT_CUT = 3.0


WALLS = ("mirror", "renormalise")


def _fold(field: np.ndarray, pad: int, n: int, mode: str, axis: int) -> np.ndarray:
    """Padded axis (n + 2 pad) -> n: "wrap" the pads (periodic), "mirror" them back in about
    the domain edges, or "drop" them (zero anyway)."""
    if mode == "drop":
        return np.take(field, np.arange(pad, pad + n), axis=axis)
    idx = np.arange(n + 2 * pad) - pad
    if mode == "wrap":
        idx = idx % n
    else:
        idx = idx % (2 * n)
        idx = np.where(idx >= n, 2 * n - 1 - idx, idx)
    onehot = np.zeros((n + 2 * pad, n))
    onehot[np.arange(n + 2 * pad), idx] = 1.0
    moved = np.moveaxis(field, axis, -1)
    return np.moveaxis(moved @ onehot, -1, axis)


def deposit(x: np.ndarray, z: np.ndarray, values: np.ndarray, grid: Grid, width: float,
            cut: float = DEFAULT_CUT, block: int | None = None, wall: str = "mirror",
            chunk: int = 1024) -> np.ndarray:
    """Kernel sum of points (x, z) carrying ``values`` (n, nf) -> fields (nf, nz, nx) per unit volume.

    Points must lie inside the domain along non-periodic axes (the caller drops or folds
    the others); along periodic axes any coordinate is wrapped.  Exact: for every field
    f, fields[f].sum() * grid.cell_volume == values[:, f].sum() to round-off.
    Points are sorted by x and processed in blocks of at most ``chunk`` points spanning at
    most ``block`` x cells (default: half a stencil), so the work arrays stay small.
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    nf = values.shape[1]
    if not width > 0:
        raise ValueError(f"kernel width must be > 0, got {width}")
    if wall not in WALLS:
        raise ValueError(f"wall treatment must be one of {', '.join(WALLS)}, got {wall!r}")
    if grid.periodic_x:
        x = grid.x_lo + np.mod(x - grid.x_lo, grid.x_hi - grid.x_lo)
    if grid.periodic_z:
        z = grid.z_lo + np.mod(z - grid.z_lo, grid.z_hi - grid.z_lo)
    nx, nz = grid.nx, grid.nz
    zmode = "wrap" if grid.periodic_z else ("drop" if wall == "renormalise" else "mirror")
    xmode = "wrap" if grid.periodic_x else ("drop" if wall == "renormalise" else "mirror")
    half_x = int(math.ceil(cut * width / grid.dx)) + 1
    Sx = 2 * half_x + 1
    padx = half_x + 1  # stencils of points inside the domain stay within these pads
    nxp = nx + 2 * padx
    out = np.zeros((nz, nf, nxp))
    if x.size:
        cellx = np.floor((x - grid.x_lo) / grid.dx).astype(np.int64)
        order = np.argsort(cellx, kind="stable")
        cs = cellx[order]
        B = block or max(Sx // 2, 8)
        cuts = np.searchsorted(cs, np.arange(cs[0], cs[-1] + B + 1, B))
        edges = np.unique(np.concatenate([np.arange(a, b, chunk) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
                                         + [[x.size]]))
        for a, b in zip(edges[:-1], edges[1:]):
            sel = order[a:b]
            _block_sum(out, x[sel], z[sel], values[sel], grid, width, cut, wall, zmode, padx)
    out = _fold(out, padx, nx, xmode, axis=2)
    return np.ascontiguousarray(out.transpose(1, 0, 2)) / grid.cell_volume


def gaussian(coord: np.ndarray, centres: np.ndarray, w: float, cut: float) -> np.ndarray:
    """exp(-u^2/2), u = (centre - coord)/w, zero for |u| > cut: (len(coord), len(centres))."""
    u2 = centres[None, :] - coord[:, None]
    u2 *= 1.0 / w
    np.square(u2, out=u2)
    inside = u2 <= cut * cut
    u2 *= -0.5
    g = np.zeros_like(u2)
    np.exp(u2, out=g, where=inside)
    return g


def _z_weights(z: np.ndarray, grid: Grid, w: float, cut: float, zmode: str):
    """Unnormalised kernel weights of points on the nz rows (dense), with the images that
    mirror ("mirror") or wrap ("wrap") the kernel mass falling outside back in, and the
    row sums (= the sum over the whole cut stencil, so rows sum to one once divided)."""
    zc = grid.z
    Wz = gaussian(z, zc, w, cut)
    length = grid.z_hi - grid.z_lo
    reach = cut * w
    if zmode != "drop":
        lo_img = z - grid.z_lo < reach + grid.dz
        hi_img = grid.z_hi - z < reach + grid.dz
        if zmode == "mirror":
            images = ((lo_img, 2 * grid.z_lo - z), (hi_img, 2 * grid.z_hi - z))
        else:
            images = ((lo_img, z - length), (hi_img, z + length))
        for rows, pos in images:
            if rows.any():
                Wz[rows] += gaussian(pos[rows], zc, w, cut)
    return Wz


def _block_sum(out, x, z, values, grid, width, cut, wall, zmode, padx):
    """Add one block of points (close in x) to ``out`` (nz, nf, nx + 2 padx).

    x: weights on the block's own padded columns (folded later); z: dense weights on the
    nz rows with mirrored / wrapped images.  Each point's weights are normalised through
    its values (values / (sum_x * sum_z)), so every point deposits exactly its values."""
    nx, nz = grid.nx, grid.nz
    nb, nf = values.shape
    if zmode != "drop" and cut * width > grid.z_hi - grid.z_lo - grid.dz:
        raise ValueError(f"kernel reach {cut * width:g} exceeds the z extent of the grid "
                         f"{grid.z_hi - grid.z_lo:g}: use a smaller --width or a taller grid")
    cellx = np.floor((x - grid.x_lo) / grid.dx).astype(np.int64)
    half = int(math.ceil(cut * width / grid.dx)) + 1
    col0 = max(int(cellx.min()) - half, -padx)
    col1 = min(int(cellx.max()) + half, nx + padx - 1)
    cols = np.arange(col0, col1 + 1)
    Wx = gaussian(x, grid.x_lo + (cols + 0.5) * grid.dx, width, cut)
    if wall == "renormalise" and not grid.periodic_x:
        Wx[:, (cols < 0) | (cols >= nx)] = 0.0
    Wz = _z_weights(z, grid, width, cut, zmode)
    tx = Wx.sum(axis=1)
    tz = Wz.sum(axis=1)
    for W, t, coord, centres, lo_, d_, n_ in ((Wx, tx, x, None, grid.x_lo, grid.dx, nx),
                                             (Wz, tz, z, None, grid.z_lo, grid.dz, nz)):
        empty = t <= 0.0
        if np.any(empty):  # kernel narrower than a cell: the nearest in-domain cell takes it all
            near = np.clip(np.floor((coord[empty] - lo_) / d_).astype(np.int64), 0, n_ - 1)
            if W is Wx:
                near = np.clip(near - col0, 0, W.shape[1] - 1)
            W[np.flatnonzero(empty), near] = 1.0
            t[empty] = 1.0
    ncol = cols.size
    M = ((values / (tx * tz)[:, None])[:, :, None] * Wx[:, None, :]).reshape(nb, nf * ncol)
    out[:, :, col0 + padx: col0 + padx + ncol] += (Wz.T @ M).reshape(nz, nf, ncol)


def cell_counts(x: np.ndarray, z: np.ndarray, grid: Grid) -> np.ndarray:
    """Number of points whose centre lies in each cell (nz, nx); points outside are ignored."""
    ix = np.floor((np.asarray(x) - grid.x_lo) / grid.dx).astype(np.int64)
    iz = np.floor((np.asarray(z) - grid.z_lo) / grid.dz).astype(np.int64)
    if grid.periodic_x:
        ix %= grid.nx
    if grid.periodic_z:
        iz %= grid.nz
    ok = (ix >= 0) & (ix < grid.nx) & (iz >= 0) & (iz < grid.nz)
    flat = np.bincount(iz[ok] * grid.nx + ix[ok], minlength=grid.nx * grid.nz)
    return flat.reshape(grid.nz, grid.nx)
