# SPDX-License-Identifier: GPL-2.0-or-later
"""Coarse graining of unequal particles: each counts with its own volume and mass, and the
saturation field (liquid per solid volume) separates liquid moving from the bed compacting."""
import numpy as np
import pytest

from cg_synth import atoms_cols, lattice, snapshot
from coarse_grain.fields import CGConfig, make_setup, snapshot_sums
from coarse_grain.pipeline import finish_window

BOX = [(-0.02, 0.02), (0.0, 0.004), (0.0, 0.016)]
A = 1.0e-3
R_SMALL, R_LARGE = 0.25e-3, 0.45e-3     # a radius ratio of 1.8
RHO_S = 2500.0


def _fields(cols, cfg):
    snap = snapshot(cols, BOX, (False, True, False))
    setup = make_setup(snap, cfg)
    sums, scal = snapshot_sums(snap, None, setup, cfg)
    return setup, finish_window(sums, 1, setup.grid.dx, setup.grid.periodic_x), scal


def _two_radii_lattice():
    p = lattice(BOX, A)
    idx = np.round((p - np.array([b[0] for b in BOX])) / A - 0.5).astype(int)
    large = (idx.sum(axis=1) % 2) == 1             # a checkerboard of the two radii
    return p, np.where(large, R_LARGE, R_SMALL)


def test_every_particle_counts_with_its_own_volume_and_mass():
    p, r = _two_radii_lattice()
    cfg = CGConfig(width=A, nx=160, nz=64, cut=6.0, wall="mirror")
    setup, f, scal = _fields(atoms_cols(p[:, 0], p[:, 1], p[:, 2], radius=r, density=RHO_S), cfg)
    vol = 4.0 / 3.0 * np.pi * r ** 3
    cell = setup.grid.cell_volume
    assert f["solid_fraction"].sum() * cell == pytest.approx(vol.sum(), rel=1e-10)
    assert f["rho"].sum() * cell == pytest.approx(RHO_S * vol.sum(), rel=1e-10)
    # the mean of the two volumes per lattice cell, not one radius cubed
    phi = f["solid_fraction"][10:-10, 20:-20]
    np.testing.assert_allclose(phi, vol.mean() / A ** 3, rtol=2e-3)
    assert abs(phi.mean() - 4.0 / 3.0 * np.pi * R_SMALL ** 3 / A ** 3) > 0.1 * phi.mean()


def test_saturation_is_liquid_per_solid_volume():
    p, r = _two_radii_lattice()
    s0 = 0.02                                      # film = 2 % of each particle's volume
    vol = 4.0 / 3.0 * np.pi * r ** 3
    cfg = CGConfig(width=A, nx=160, nz=64, cut=6.0, wall="mirror")
    _, f, _ = _fields(atoms_cols(p[:, 0], p[:, 1], p[:, 2], radius=r, density=RHO_S, film=s0 * vol), cfg)
    sat = f["saturation"]
    np.testing.assert_allclose(sat[np.isfinite(sat)], s0, rtol=1e-9)
    np.testing.assert_allclose(f["Q"], s0 * f["solid_fraction"], rtol=1e-9, atol=1e-30)


def test_compaction_changes_q_but_not_saturation():
    """The same particles and films in a denser lattice: Q rises with the solid fraction,
    the saturation does not (what the drain reports beside Q, docs/model.md §4)."""
    cfg = CGConfig(width=A, nx=80, nz=32, cut=6.0, wall="mirror")
    out, counts = [], []
    for spacing in (A, 0.9 * A):
        p = lattice(BOX, spacing)
        counts.append(len(p))
        vol = 4.0 / 3.0 * np.pi * R_SMALL ** 3
        _, f, _ = _fields(atoms_cols(p[:, 0], p[:, 1], p[:, 2], radius=R_SMALL, film=0.01 * vol), cfg)
        mid = (slice(8, -8), slice(15, -15))
        out.append((f["Q"][mid].mean(), np.nanmean(f["saturation"][mid])))
    (q1, s1), (q2, s2) = out
    assert counts[1] > 1.2 * counts[0]
    assert q2 / q1 == pytest.approx(counts[1] / counts[0], rel=0.02)
    assert s2 == pytest.approx(s1, rel=1e-9)


def test_no_particles_no_saturation():
    p, r = _two_radii_lattice()
    keep = p[:, 2] < 0.008                         # the upper half of the box is empty
    cfg = CGConfig(width=A, nx=80, nz=32, cut=3.0, wall="mirror", zlim=(0.0, 0.016))
    setup, f, _ = _fields(atoms_cols(p[keep, 0], p[keep, 1], p[keep, 2], radius=r[keep], film=1e-12), cfg)
    top = setup.grid.z > 0.014
    assert np.isnan(f["saturation"][top]).all()
    assert np.isfinite(f["saturation"][setup.grid.z < 0.006]).all()
