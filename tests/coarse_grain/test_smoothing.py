# SPDX-License-Identifier: GPL-2.0-or-later
"""The CG kernel applied to continuum fields is the CG's own deposit, to round-off."""
import numpy as np
import pytest

from coarse_grain.grid import Grid
from coarse_grain.kernel import deposit
from coarse_grain.smoothing import Axis, apply, axis_matrix, fold, fold_matrix, profile_smoothing, half_cell_x_matrix, kernel_weights, \
    window_groups


@pytest.mark.parametrize("wall,px", [("mirror", False), ("renormalise", False), ("mirror", True)])
def test_weights_are_deposit_to_round_off(wall, px):
    g = Grid(-12.15, 12.15, -2.15, 9.0, 160, 70, 5.0, periodic_x=px)
    rng = np.random.default_rng(3)
    # points everywhere, many close to the edges (where the mirror / renormalisation acts)
    edge = lambda lo, hi: np.concatenate([rng.uniform(lo, hi, 40), lo + rng.uniform(0, 0.5, 5),  # noqa: E731
                                          hi - rng.uniform(0, 0.5, 5)])
    x, z = edge(g.x_lo, g.x_hi), edge(g.z_lo, g.z_hi)
    wx = kernel_weights(x, Axis(g.x_lo, g.x_hi, g.nx, px), 1.0, wall=wall)
    wz = kernel_weights(z, Axis(g.z_lo, g.z_hi, g.nz), 1.0, wall=wall)
    assert np.allclose(wx.sum(axis=1), 1, atol=1e-13) and np.allclose(wz.sum(axis=1), 1, atol=1e-13)
    for k in range(x.size):
        F = deposit(x[k:k + 1], z[k:k + 1], np.ones((1, 1)), g, 1.0, wall=wall)[0] * g.cell_volume
        np.testing.assert_allclose(np.outer(wz[k], wx[k]), F, rtol=0, atol=1e-14)


def test_continuum_field_smoothed_like_particles():
    # a continuum field on [0, 10] x [0, 6] deposited cell by cell equals apply(Mz, Q, Mx)
    g = Grid(-12.15, 12.15, -2.15, 9.0, 160, 70, 1.0)
    xc = (np.arange(40) + 0.5) * 0.25
    zc = (np.arange(24) + 0.5) * 0.25
    rng = np.random.default_rng(0)
    Q = 1 + 0.3 * rng.standard_normal((zc.size, xc.size))
    Mx = axis_matrix(xc, 0.25, Axis(g.x_lo, g.x_hi, g.nx), 1.0)
    Mz = axis_matrix(zc, 0.25, Axis(g.z_lo, g.z_hi, g.nz), 1.0)
    X, Z = np.meshgrid(xc, zc)
    F = deposit(X.ravel(), Z.ravel(), (Q * 0.25 * 0.25).ravel()[:, None], g, 1.0)[0]
    np.testing.assert_allclose(apply(Mz, Q, Mx), F, rtol=1e-12, atol=1e-13)
    # mass conserved; a uniform field stays uniform > 3 w from its edges and spills over them
    assert apply(Mz, Q, Mx).sum() * g.dx * g.dz == pytest.approx(Q.sum() * 0.25 ** 2, rel=1e-12)
    U = apply(Mz, np.ones_like(Q), Mx)
    inner = np.ix_((g.z > 2.95) & (g.z < 3.05), (g.x > 3.05) & (g.x < 6.95))
    assert U[inner].size and np.allclose(U[inner], 1, atol=5e-4)      # ripple of 0.25-spaced points
    top = np.argmin(abs(g.z - 6.0))
    assert 0.4 < U[top, np.argmin(abs(g.x - 5))] < 0.6          # half the kernel above the surface


def test_the_data_fold_is_the_matrix_fold():
    """fold (cg/fields.h5 onto the half cell, np.interp per row) and fold_matrix (the linear
    operator of the continuum prediction) are one fold: equal to round-off, off-centre too."""
    rng = np.random.default_rng(3)
    for x_mid in (0.0, 0.3):
        x = np.sort(rng.uniform(-4, 4, 37)) + x_mid
        F = rng.normal(size=(3, 5, x.size))
        xh, Fh = fold(x, F, x_mid)
        xm, P = fold_matrix(x, x_mid)
        np.testing.assert_array_equal(xh, xm)
        np.testing.assert_allclose(Fh, F @ P.T, rtol=0, atol=1e-14)
    half = np.linspace(0.5, 3.5, 4)
    assert fold(half, np.ones((2, 4)))[1].shape == (2, 4)         # a half cell stays as it is


def test_half_cell_fold():
    ax = Axis(-5.0, 5.0, 50)
    xh, P = fold_matrix(ax.centres)
    assert np.allclose(xh, ax.centres[25:]) and np.allclose(P.sum(axis=1), 1)
    F = ax.centres ** 3 + ax.centres ** 2           # folding keeps the even part
    assert np.allclose(P @ F, xh ** 2)
    # the half-cell matrix of a symmetric source = the whole-cell matrix on the right half
    c = (np.arange(20) + 0.5) * 0.25
    xh, M = half_cell_x_matrix(c, 0.25, ax, 1.0)
    full = axis_matrix(np.concatenate([-c[::-1], c]), 0.25, ax, 1.0)
    q = np.exp(-c)
    np.testing.assert_allclose(M @ q, (full @ np.concatenate([q[::-1], q]))[25:], rtol=1e-12)


def test_window_groups():
    assert [g.tolist() for g in window_groups(7, 3)] == [[0, 1, 2], [3, 4, 5], [6]]
    with pytest.raises(ValueError):
        window_groups(4, 0)


def test_profile_smoothing_is_the_mirrored_kernel_mean():
    """The paper comparison's smoothing of a profile: the CG Gaussian (std w, cut 3 w) with its
    images at the slit and the wall, as an average (a uniform profile stays uniform)."""
    x = (np.arange(30) + 0.5) * 0.5                    # half cell [0, 15], d_p units
    K = profile_smoothing(x, width=1.0, hi=15.0)
    np.testing.assert_allclose(K @ np.full(x.size, 2.5), 2.5, rtol=1e-14)
    ref = np.zeros((x.size, x.size))
    for img in (x, -x, 30.0 - x):                      # the formula, written out
        d = x[:, None] - img[None, :]
        ref += np.where(np.abs(d) <= 3.0, np.exp(-0.5 * d ** 2), 0.0)
    np.testing.assert_allclose(K, ref / ref.sum(axis=1, keepdims=True), rtol=1e-13, atol=1e-16)
    assert np.count_nonzero(K[0]) == 7      # x = 0.25 reaches 3.25; its slit image falls on the same cells
