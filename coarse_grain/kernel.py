"""Gaussian coarse-graining kernel on the (x, z) grid, separable and vectorised.

Each point i (a particle centre or a Gauss-Legendre point of a liquid bridge) carries
quantities m_i (liquid volume, mass, momentum, ...).  Its kernel is the product of two 1D
Gaussians of standard deviation w, averaged over the periodic y length (MODEL.md section 4):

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

Cost: the per-axis weights are small dense stencils; the 2D sum is a matrix product
Wz^T diag(m) Wx done in blocks of points sorted by their x stencil, so that each product
only spans the x columns its points reach (no Python loop over points).
"""
from __future__ import annotations

import math

import numpy as np

from coarse_grain.grid import Grid

DEFAULT_CUT = 3.0


WALLS = ("mirror", "renormalise")


def axis_weights(coord: np.ndarray, lo: float, d: float, n: int, w: float, periodic: bool,
                 cut: float = DEFAULT_CUT, wall: str = "mirror") -> tuple[np.ndarray, np.ndarray]:
    """Normalised 1D Gaussian weights of points on cells [lo + i d, lo + (i+1) d), i in [0, n).

    Returns (start, weights): weights[p, k] belongs to the (unwrapped) cell start[p] + k and
    every row sums to 1 (wall "renormalise": over cells inside the domain; otherwise over
    all its cells, those outside to be wrapped (periodic) or mirrored back in by the caller).
    A point whose cut kernel reaches no cell centre (w much smaller than d) gets weight 1
    on its nearest in-domain cell.
    """
    half = int(math.ceil(cut * w / d)) + 1
    S = 2 * half + 1
    start = np.floor((coord - lo) / d).astype(np.int64) - half
    base = (lo + (start + 0.5) * d - coord) / w  # u of the first stencil cell
    u2 = base[:, None] + (np.arange(S) * (d / w))[None, :]
    np.square(u2, out=u2)
    inside = u2 <= cut * cut
    np.multiply(u2, -0.5, out=u2)
    wts = np.zeros_like(u2)
    np.exp(u2, out=wts, where=inside)
    if not periodic and wall == "renormalise":  # only rows whose stencil sticks out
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


def _map_cells(cells: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Unwrapped cell indices -> [0, n): "wrap" (periodic) or "mirror" about the edges."""
    if mode == "wrap":
        return cells % n
    if cells.size and cells.min() >= -n and cells.max() < 2 * n:  # one reflection at most
        m = np.where(cells < 0, -1 - cells, cells)
        return np.where(m >= n, 2 * n - 1 - m, m)
    m = cells % (2 * n)
    return np.where(m >= n, 2 * n - 1 - m, m)


def deposit(x: np.ndarray, z: np.ndarray, values: np.ndarray, grid: Grid, width: float,
            cut: float = DEFAULT_CUT, block: int | None = None, wall: str = "mirror") -> np.ndarray:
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
    if wall not in WALLS:
        raise ValueError(f"wall treatment must be one of {', '.join(WALLS)}, got {wall!r}")
    if grid.periodic_x:
        x = grid.x_lo + np.mod(x - grid.x_lo, grid.x_hi - grid.x_lo)
    if grid.periodic_z:
        z = grid.z_lo + np.mod(z - grid.z_lo, grid.z_hi - grid.z_lo)
    nx, nz = grid.nx, grid.nz
    sx, wx = axis_weights(x, grid.x_lo, grid.dx, nx, width, grid.periodic_x, cut, wall)
    sz, wz = axis_weights(z, grid.z_lo, grid.dz, nz, width, grid.periodic_z, cut, wall)
    Sx, Sz = wx.shape[1], wz.shape[1]
    # z: each point's stencil is mapped onto the nz rows at once (wrap / mirror / drop);
    # x: stencils go to padded columns, folded once at the end
    zmode = "wrap" if grid.periodic_z else ("drop" if wall == "renormalise" else "mirror")
    xmode = "wrap" if grid.periodic_x else ("drop" if wall == "renormalise" else "mirror")
    # only stencils that stick out of [0, nz) need mapping (and may then hit a cell twice)
    zedge = (sz < 0) | (sz + Sz > nz)
    ecells = sz[zedge, None] + np.arange(Sz)[None, :]
    ew = wz[zedge]
    if zmode == "drop":
        keep = (ecells >= 0) & (ecells < nz)
        ecells = np.where(keep, ecells, 0)
        ew = np.where(keep, ew, 0.0)
    else:
        ecells = _map_cells(ecells, nz, zmode)
    eindex = np.full(x.size, -1, dtype=np.int64)
    eindex[zedge] = np.arange(int(zedge.sum()))
    padx = Sx // 2 + 1  # stencils of points inside the domain stay within these pads
    sx = np.clip(sx, -padx, nx + padx - Sx)
    nxp = nx + 2 * padx
    out = np.zeros((nz, nf, nxp))
    if x.size:
        B = block or max(Sx // 2, 8)
        order = np.argsort(sx, kind="stable")
        sxs = sx[order]
        bounds = np.searchsorted(sxs, np.arange(sxs[0], sxs[-1] + B + 1, B))
        for a, b in zip(bounds[:-1], bounds[1:]):
            if a == b:
                continue
            sel = order[a:b]
            col0 = int(sxs[a])
            ncol = int(sxs[b - 1]) - col0 + Sx
            nb = b - a
            base = np.arange(nb) * ncol + (sx[sel] - col0)
            Wx = np.zeros(nb * ncol)
            Wx[(base[:, None] + np.arange(Sx)).ravel()] = wx[sel].ravel()
            Wz = np.zeros(nb * nz)
            inner = ~zedge[sel]
            zbase = np.flatnonzero(inner) * nz + sz[sel][inner]
            Wz[(zbase[:, None] + np.arange(Sz)).ravel()] = wz[sel][inner].ravel()
            if not inner.all():
                rows = np.flatnonzero(~inner)
                k = eindex[sel[rows]]
                np.add.at(Wz, (rows[:, None] * nz + ecells[k]).ravel(), ew[k].ravel())
            Wz = Wz.reshape(nb, nz)
            M = (values[sel][:, :, None] * Wx.reshape(nb, 1, ncol)).reshape(nb, nf * ncol)
            out[:, :, col0 + padx: col0 + padx + ncol] += (Wz.T @ M).reshape(nz, nf, ncol)
    out = _fold(out, padx, nx, xmode, axis=2)
    return np.ascontiguousarray(out.transpose(1, 0, 2)) / grid.cell_volume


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
