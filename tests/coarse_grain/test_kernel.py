# SPDX-License-Identifier: GPL-2.0-or-later
"""Kernel and field sums on synthetic particle sets with known answers."""
import math

import numpy as np
import pytest
from scipy.special import erf

from coarse_grain.grid import Grid
from coarse_grain.kernel import deposit

W = 1.0e-3  # kernel std (m)


def grid(nx=80, nz=40, px=False, pz=False):
    return Grid(-0.01, 0.01, 0.0, 0.01, nx, nz, 0.004, periodic_x=px, periodic_z=pz)


def test_one_particle_exact_total_and_gaussian_shape():
    g = grid()
    x0, z0, m = 0.00037, 0.0051, 2.5e-9
    F = deposit([x0], [z0], [[m]], g, W)[0]
    assert F.sum() * g.cell_volume == pytest.approx(m, rel=1e-12)
    # the cut (3w) kernel renormalised: a Gaussian / (erf(3/sqrt 2) per axis), sampled at centres
    gx = np.exp(-0.5 * ((g.x - x0) / W) ** 2) * (np.abs(g.x - x0) <= 3 * W)
    gz = np.exp(-0.5 * ((g.z - z0) / W) ** 2) * (np.abs(g.z - z0) <= 3 * W)
    expect = m * np.outer(gz / (gz.sum() * g.dz), gx / (gx.sum() * g.dx)) / g.length_y
    np.testing.assert_allclose(F, expect, rtol=1e-12, atol=1e-12 * F.max())
    # and that is the continuous Gaussian of std w to sampling accuracy: peak value and width
    peak = m / (2 * math.pi * W * W * g.length_y) / erf(3 / math.sqrt(2)) ** 2
    iz, ix = np.unravel_index(np.argmax(F), F.shape)
    r2 = (g.x[ix] - x0) ** 2 + (g.z[iz] - z0) ** 2
    assert F[iz, ix] == pytest.approx(peak * math.exp(-0.5 * r2 / W ** 2), rel=2e-3)
    prof = F.sum(axis=0)
    var = np.sum(prof * (g.x - x0) ** 2) / prof.sum()
    sigma_cut = W * math.sqrt(1 - 3 * math.sqrt(2 / math.pi) * math.exp(-4.5) / erf(3 / math.sqrt(2)))
    assert math.sqrt(var) == pytest.approx(sigma_cut, rel=1e-2)


@pytest.mark.parametrize("x0,z0", [(-0.0099, 0.0001), (0.01, 0.01), (0.0, 0.0), (-0.0095, 0.005)])
def test_particle_at_wall_keeps_its_mass(x0, z0):
    g = grid()
    F = deposit([x0], [z0], [[1.0]], g, W)[0]
    assert F.sum() * g.cell_volume == pytest.approx(1.0, rel=1e-12)
    assert np.all(F >= 0)


def test_periodic_axis_wraps_the_kernel():
    g = grid(px=True)
    F = deposit([0.0099], [0.005], [[1.0]], g, W)[0]
    assert F.sum() * g.cell_volume == pytest.approx(1.0, rel=1e-12)
    prof = F.sum(axis=0)
    # wrapped: the cell just across the boundary holds as much as its mirror inside
    d_in = prof[-1 - 3]   # centre at x_hi - 3.5 dx
    d_out = prof[2]       # centre at x_lo + 2.5 dx == x_hi + 2.5 dx
    dist_in = abs(g.x[-4] - 0.0099)
    dist_out = abs(g.x[2] + 0.02 - 0.0099)
    assert d_out == pytest.approx(d_in * math.exp(-0.5 * (dist_out ** 2 - dist_in ** 2) / W ** 2), rel=1e-9)


def test_kernel_narrower_than_cell_still_exact():
    g = grid(nx=10, nz=5)
    rng = np.random.default_rng(0)
    x, z = rng.uniform(-0.01, 0.01, 50), rng.uniform(0, 0.01, 50)
    m = rng.uniform(1, 2, (50, 1))
    F = deposit(x, z, m, g, 1e-5)
    assert F.sum() * g.cell_volume == pytest.approx(m.sum(), rel=1e-12)


def test_blocking_does_not_change_the_result():
    g = grid(120, 50)
    rng = np.random.default_rng(1)
    x, z = rng.uniform(-0.01, 0.01, 3000), rng.uniform(0, 0.01, 3000)
    v = rng.normal(size=(3000, 3))
    a = deposit(x, z, v, g, W, block=7)
    b = deposit(x, z, v, g, W, block=1000)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(a).max())


@pytest.mark.parametrize("wall", ["mirror", "renormalise"])
def test_wall_treatments_conserve_and_mirror_reflects(wall):
    g = grid()
    x0 = -0.0098  # 0.2 w from the wall at x = -0.01
    F = deposit([x0], [0.005], [[1.0]], g, W, wall=wall)[0]
    assert F.sum() * g.cell_volume == pytest.approx(1.0, rel=1e-12)
    if wall == "mirror":  # = the particle plus its image at -0.0102, sampled inside
        gx = sum(np.exp(-0.5 * ((g.x - c) / W) ** 2) * (np.abs(g.x - c) <= 3 * W) for c in (x0, -0.0102))
        prof = F.sum(axis=0)
        np.testing.assert_allclose(prof / prof.sum(), gx / gx.sum(), rtol=1e-9, atol=1e-15)
