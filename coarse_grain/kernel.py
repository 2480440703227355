"""Gaussian coarse-graining kernel on the (x, z) grid, separable and vectorised.

Each point i (a particle centre or a Gauss-Legendre point of a liquid bridge) carries
quantities m_i (liquid volume, mass, momentum, ...).  Its kernel is the product of two 1D
Gaussians of standard deviation w, averaged over the periodic y length (MODEL.md section 4):

    F(x, z) = sum_i m_i gx_i(x) gz_i(z) / L_y,

sampled at the cell centres and cut at |r| > cut * w (default 3 w).

Wall treatment (exact conservation): per point and per axis the sampled weights are
renormalised to sum to one over the cells that lie inside the domain and inside the cut,
so the kernel mass that would fall outside a (non-periodic) wall, or beyond the cut, is
given back to the point's own in-domain cells.  Hence sum(F) * cell_volume = sum(m) to
round-off, for every point whose centre is in the domain, also next to a wall.  Near a wall
(closer than 3 w) the kernel is therefore narrower than elsewhere: fields there are not a
plain Gaussian average (documented in docs/coarse_graining.md).  Periodic axes wrap.

Cost: the per-axis weights are small dense stencils; the 2D sum is a matrix product
Wz^T diag(m) Wx done in blocks of points sorted by their x stencil, so that each product
only spans the x columns its points reach (no Python loop over points).
"""
from __future__ import annotations

import math

import numpy as np

from coarse_grain.grid import Grid

DEFAULT_CUT = 3.0


def axis_weights(coord: np.ndarray, lo: float, d: float, n: int, w: float, periodic: bool,
                 cut: float = DEFAULT_CUT) -> tuple[np.ndarray, np.ndarray]:
    """Normalised 1D Gaussian weights of points on cells [lo + i d, lo + (i+1) d), i in [0, n).

    Returns (start, weights): weights[p, k] belongs to the (unwrapped) cell start[p] + k and
    every row sums to 1 over cells inside the domain (periodic: any cell, to be wrapped).
    A point whose cut kernel reaches no cell centre (w much smaller than d) gets weight 1
    on its nearest in-domain cell.
    """
    half = int(math.ceil(cut * w / d)) + 1
    S = 2 * half + 1
    start = np.floor((coord - lo) / d).astype(np.int64) - half
    base = (lo + (start + 0.5) * d - coord) / w  # u of the first stencil cell
    u2 = base[:, None] + (np.arange(S) * (d / w))[None, :]
    np.square(u2, out=u2)
    beyond = u2 > cut * cut
    wts = np.exp(np.multiply(u2, -0.5, out=u2), out=u2)
    np.putmask(wts, beyond, 0.0)
    if not periodic:  # only rows whose stencil sticks out of the domain
        edge = np.flatnonzero((start < 0) | (start + S > n))
        if edge.size:
            cells = start[edge, None] + np.arange(S)[None, :]
            sub = wts[edge]
            sub[(cells < 0) | (cells >= n)] = 0.0
            wts[edge] = sub
    total = wts.sum(axis=1)
    empty = total <= 0.0
    if np.any(empty):  # kernel narrower than a cell: nearest in-domain cell takes it all
        nearest = np.floor((coord[empty] - lo) / d).astype(np.int64)
        if not periodic:
            nearest = np.clip(nearest, 0, n - 1)
        k = np.clip(nearest - start[empty], 0, 2 * half)
        wts[empty] = 0.0
        wts[np.flatnonzero(empty), k] = 1.0
        total[empty] = 1.0
    wts /= total[:, None]
    return start, wts


def _fold(field: np.ndarray, pad: int, n: int, periodic: bool, axis: int) -> np.ndarray:
    """Padded axis (n + 2 pad) -> n: wrap the pads (periodic) or drop them (zero anyway)."""
    if not periodic:
        return np.take(field, np.arange(pad, pad + n), axis=axis)
    idx = (np.arange(n + 2 * pad) - pad) % n
    onehot = np.zeros((n + 2 * pad, n))
    onehot[np.arange(n + 2 * pad), idx] = 1.0
    moved = np.moveaxis(field, axis, -1)
    return np.moveaxis(moved @ onehot, -1, axis)


def deposit(x: np.ndarray, z: np.ndarray, values: np.ndarray, grid: Grid, width: float,
            cut: float = DEFAULT_CUT, block: int | None = None) -> np.ndarray:
    """Kernel sum of points (x, z) carrying ``values`` (n, nf) -> fields (nf, nz, nx) per unit volume.

    Points must lie inside the domain along non-periodic axes (the caller drops or folds
    the others); along periodic axes any coordinate is wrapped.  Exact: for every field
    f, fields[f].sum() * grid.cell_volume == values[:, f].sum() to round-off.
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    nf = values.shape[1]
    if not width > 0:
        raise ValueError(f"kernel width must be > 0, got {width}")
    if grid.periodic_x:
        x = grid.x_lo + np.mod(x - grid.x_lo, grid.x_hi - grid.x_lo)
    if grid.periodic_z:
        z = grid.z_lo + np.mod(z - grid.z_lo, grid.z_hi - grid.z_lo)
    sx, wx = axis_weights(x, grid.x_lo, grid.dx, grid.nx, width, grid.periodic_x, cut)
    sz, wz = axis_weights(z, grid.z_lo, grid.dz, grid.nz, width, grid.periodic_z, cut)
    Sx, Sz = wx.shape[1], wz.shape[1]
    padx = Sx // 2 + 1  # stencils of points inside the domain stay within these pads
    padz = Sz // 2 + 1
    sx = np.clip(sx, -padx, grid.nx + padx - Sx)
    sz = np.clip(sz, -padz, grid.nz + padz - Sz)
    nxp, nzp = grid.nx + 2 * padx, grid.nz + 2 * padz
    out = np.zeros((nf, nzp, nxp))
    if x.size:
        B = block or max(Sx, 16)
        order = np.argsort(sx, kind="stable")
        sxs = sx[order]
        first = sxs[0]
        bounds = np.searchsorted(sxs, np.arange(first, sxs[-1] + B + 1, B))
        for a, b in zip(bounds[:-1], bounds[1:]):
            if a == b:
                continue
            sel = order[a:b]
            col0 = sxs[a]
            ncol = int(sxs[b - 1] - col0) + Sx
            nb = b - a
            rows = np.arange(nb)[:, None]
            Wx = np.zeros((nb, ncol))
            Wx[rows, (sx[sel] - col0)[:, None] + np.arange(Sx)] = wx[sel]
            Wz = np.zeros((nb, nzp))
            Wz[rows, (sz[sel] + padz)[:, None] + np.arange(Sz)] = wz[sel]
            if not grid.periodic_z:  # the pads carry zero weight: skip them in the product
                Wz = Wz[:, padz:padz + grid.nz]
            M = (values[sel][:, :, None] * Wx[:, None, :]).reshape(nb, nf * ncol)
            R = (Wz.T @ M).reshape(-1, nf, ncol)
            z0 = 0 if grid.periodic_z else padz
            out[:, z0:z0 + R.shape[0], col0 + padx: col0 + padx + ncol] += R.transpose(1, 0, 2)
    out = _fold(out, padx, grid.nx, grid.periodic_x, axis=2)
    out = _fold(out, padz, grid.nz, grid.periodic_z, axis=1)
    return out / grid.cell_volume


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
