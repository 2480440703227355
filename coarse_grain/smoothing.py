# SPDX-License-Identifier: GPL-2.0-or-later
"""The coarse-graining kernel applied to a continuum field (like-with-like comparisons).

A coarse-grained DEM field is a kernel sum (coarse_grain.kernel.deposit, docs/model.md §4), so a
continuum field Q(x, z) is comparable with it only after the very same operation: each
continuum cell is a point carrying its liquid Q dA (per unit y), deposited on the CG grid with
the CG's Gaussian of standard deviation w cut at ``cut`` w, weights sampled at the CG cell
centres and normalised per point and per axis, and the kernel mass that falls outside a
non-periodic grid edge mirrored back in (or dropped and renormalised: ``wall``) - exactly as
``deposit`` does (tests/coarse_grain/test_smoothing.py checks equality to round-off).  The
grid edges are those of the CG grid (a wetshear CG grid covers the glued wall layers and 3 d_p
above the surface), so the continuum's liquid near the plate, side wall and surface spills
into the same cells as the DEM particles' does.

The operation is separable and linear: ``F_cg = Mz @ Q @ Mx.T`` with one matrix per axis
(:func:`axis_matrix`); a half-cell field (x >= 0, mirror symmetric about the slit) is
deposited at +x and -x and folded back as the DEM fields are (:func:`fold_matrix`, the same
linear interpolation as :func:`fold`, which folds cg/fields.h5 for the analysis).  Units: any, as long as points,
grid and width share them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coarse_grain.kernel import DEFAULT_CUT, WALLS, gaussian


@dataclass(frozen=True)
class Axis:
    """One axis of a CG grid: n cells over [lo, hi]; periodic axes wrap the kernel."""

    lo: float
    hi: float
    n: int
    periodic: bool = False

    @property
    def d(self) -> float:
        return (self.hi - self.lo) / self.n

    @property
    def centres(self) -> np.ndarray:
        return self.lo + (np.arange(self.n) + 0.5) * self.d


def kernel_weights(points, axis: Axis, width: float, cut: float = DEFAULT_CUT, wall: str = "mirror") -> np.ndarray:
    """(len(points), axis.n) weights of points on the cells of one axis, each row summing to 1.

    The Gaussian exp(-u^2/2), u = (centre - point)/width, is sampled at the cell centres of the
    axis padded by the kernel's reach, zero beyond ``cut`` widths; padded cells are wrapped
    (periodic), reflected about the edges ("mirror": cell i < 0 -> -1 - i) or dropped
    ("renormalise"), and every row is divided by its sum.  A point whose kernel misses every
    cell centre (width below a cell) puts its weight on its own cell - all as
    coarse_grain.kernel.deposit.
    """
    if not width > 0:
        raise ValueError(f"kernel width must be > 0, got {width}")
    if wall not in WALLS:
        raise ValueError(f"wall treatment must be one of {', '.join(WALLS)}, got {wall!r}")
    p = np.atleast_1d(np.asarray(points, float))
    n, d = axis.n, axis.d
    if axis.periodic:
        p = axis.lo + np.mod(p - axis.lo, axis.hi - axis.lo)
    pad = int(math.ceil(cut * width / d)) + 1
    cells = np.arange(-pad, n + pad)
    u = (axis.lo + (cells + 0.5) * d)[None, :] - p[:, None]
    u /= width
    g = np.where(u * u <= cut * cut, np.exp(-0.5 * u * u), 0.0)
    if axis.periodic:
        idx = np.mod(cells, n)
    elif wall == "mirror":
        idx = np.mod(cells, 2 * n)
        idx = np.where(idx >= n, 2 * n - 1 - idx, idx)
    else:
        keep = (cells >= 0) & (cells < n)
        g[:, ~keep] = 0.0
        idx = np.clip(cells, 0, n - 1)
    flat = (np.arange(p.size)[:, None] * n + idx[None, :]).ravel()
    W = np.bincount(flat, weights=g.ravel(), minlength=p.size * n).reshape(p.size, n)
    tot = W.sum(axis=1)
    empty = tot <= 0
    if np.any(empty):
        own = np.clip(np.floor((p[empty] - axis.lo) / d).astype(np.int64), 0, n - 1)
        W[np.flatnonzero(empty), own] = 1.0
        tot[empty] = 1.0
    return W / tot[:, None]


def axis_matrix(src_centres, src_size, axis: Axis, width: float, cut: float = DEFAULT_CUT,
                wall: str = "mirror", sub: int = 1) -> np.ndarray:
    """(axis.n, len(src)) matrix taking a density on source cells (centres, sizes) to the CG
    density on ``axis``: each source cell is ``sub`` equal points spread over its extent, each
    carrying density x its share of the cell size, deposited and divided by the CG cell size."""
    c = np.atleast_1d(np.asarray(src_centres, float))
    h = np.broadcast_to(np.asarray(src_size, float), c.shape)
    if sub < 1:
        raise ValueError(f"sub-points per cell must be >= 1, got {sub}")
    off = (np.arange(sub) + 0.5) / sub - 0.5
    pts = (c[:, None] + off[None, :] * h[:, None]).ravel()
    W = kernel_weights(pts, axis, width, cut, wall).reshape(c.size, sub, axis.n).sum(axis=1)
    return (W * (h / sub)[:, None]).T / axis.d


def half_centres(x_full, x_mid: float = 0.0) -> np.ndarray:
    """The centres s > 0 of a whole-cell grid relative to its mirror plane x_mid, ascending: the
    grid of a field folded onto the half cell (fold, fold_matrix)."""
    x = np.asarray(x_full, float) - x_mid
    return np.sort(np.abs(x[x > 0]))


def fold(x_full, F, x_mid: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(x_half, F_half): F (..., n_full) averaged at x_mid + s and x_mid - s onto the half-cell
    centres s (half_centres; linear interpolation, clamped at the ends: fold_matrix(x_full) @ F
    to round-off), for a stack of data fields (np.interp per row).  A grid with no centre below
    x_mid is a half cell already: returned as it is."""
    x = np.asarray(x_full, float) - x_mid
    if x.min() >= 0:
        return np.asarray(x_full, float), F
    xh = half_centres(x_full, x_mid)
    rows = np.asarray(F).reshape(-1, x.size)
    out = np.empty((rows.shape[0], xh.size))
    for i, row in enumerate(rows):    # rows only (nt*nz), each np.interp is vectorised over x
        out[i] = 0.5 * (np.interp(xh, x, row) + np.interp(-xh, x, row))
    return xh, out.reshape(np.shape(F)[:-1] + (xh.size,))


def fold_matrix(x_full, x_mid: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(x_half, P): P (n_half, n_full) averages F(x_mid + s) and F(x_mid - s) at the centres
    s > 0 of the grid (linear interpolation, clamped at the ends), so P @ F is the field folded
    onto the half cell (fold's matrix, for the linear operators of a continuum prediction)."""
    x = np.asarray(x_full, float) - x_mid
    xh = half_centres(x_full, x_mid)
    P = np.zeros((xh.size, x.size))
    for sign in (1.0, -1.0):
        q = np.clip(sign * xh, x[0], x[-1])
        j = np.clip(np.searchsorted(x, q) - 1, 0, x.size - 2)
        w = (q - x[j]) / (x[j + 1] - x[j])
        rows = np.arange(xh.size)
        np.add.at(P, (rows, j), 0.5 * (1 - w))
        np.add.at(P, (rows, j + 1), 0.5 * w)
    return xh, P


def half_cell_x_matrix(src_centres, src_size, axis: Axis, width: float, x_mid: float = 0.0,
                       cut: float = DEFAULT_CUT, wall: str = "mirror", sub: int = 1):
    """(x_half, M): a half-cell density (source cells at x_mid + c, c >= 0, mirror symmetric
    about x_mid) deposited on the whole-cell ``axis`` at x_mid +- c and folded onto its centres
    x_half > 0 (relative to x_mid): M (n_half, n_src)."""
    c = np.asarray(src_centres, float)
    both = np.concatenate([x_mid + c, x_mid - c])
    h = np.broadcast_to(np.asarray(src_size, float), c.shape)
    full = axis_matrix(both, np.concatenate([h, h]), axis, width, cut, wall, sub)
    full = full[:, :c.size] + full[:, c.size:]
    xh, P = fold_matrix(axis.centres, x_mid)
    return xh, P @ full


def profile_smoothing(x, width: float = 1.0, cut: float = DEFAULT_CUT, hi: float | None = None) -> np.ndarray:
    """(n, n) matrix smoothing a profile on the half-cell centres ``x`` (uniform, in [0, hi]) by
    the CG kernel along x: the Gaussian of std ``width`` cut at ``cut`` widths (coarse_grain.kernel,
    docs/model.md §4), mirrored at the slit x = 0 (symmetry) and at the wall x = hi (the CG's
    mirror wall treatment), rows normalised so that a uniform profile stays uniform.  A gather
    (each output a weighted mean of the profile), where axis_matrix deposits."""
    x = np.asarray(x, float)
    hi = float(x[-1] + 0.5 * (x[1] - x[0])) if hi is None else hi
    K = sum(gaussian(x, img, width, cut) for img in (x, -x, 2 * hi - x))   # the profile and its mirror images
    return K / K.sum(axis=1, keepdims=True)


def apply(Mz: np.ndarray, F: np.ndarray, Mx: np.ndarray) -> np.ndarray:
    """Mz @ F @ Mx.T over the last two axes of F (..., nz_src, nx_src): two large GEMMs on one
    BLAS thread (many small threaded products stall on a busy machine)."""
    from coarse_grain.blas import single_thread

    F = np.asarray(F, float)
    lead = F.shape[:-2]
    nz, nx = F.shape[-2:]
    with single_thread():
        G = F.reshape(-1, nx) @ Mx.T                                        # (... nz, nxd)
        G = G.reshape(-1, nz, Mx.shape[0]).transpose(1, 0, 2).reshape(nz, -1)
        H = (Mz @ G).reshape(Mz.shape[0], -1, Mx.shape[0]).transpose(1, 0, 2)
    return np.ascontiguousarray(H).reshape(lead + (Mz.shape[0], Mx.shape[0]))


def window_groups(n_snapshots: int, window: int) -> list[np.ndarray]:
    """Snapshot indices of each CG time window: [k N, (k+1) N), the last one possibly shorter
    (coarse_grain.pipeline)."""
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    return [np.arange(a, min(a + window, n_snapshots)) for a in range(0, n_snapshots, window)]
