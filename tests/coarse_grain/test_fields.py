# SPDX-License-Identifier: GPL-2.0-or-later
"""Fields of synthetic particle sets: uniform lattice, linear velocity, liquid bookkeeping."""
import numpy as np
import pytest

from cg_synth import atoms_cols, bridge_cols, lattice, snapshot
from coarse_grain.fields import CGConfig, make_setup, snapshot_sums
from coarse_grain.pipeline import finish_window

BOX = [(-0.02, 0.02), (0.0, 0.004), (0.0, 0.016)]
A = 1.0e-3          # lattice spacing
R = 0.4e-3          # radius
RHO_S = 2500.0


def fields_of(cols, cfg, box=BOX, periodic=(False, True, False), bridges=None):
    snap = snapshot(cols, box, periodic)
    setup = make_setup(snap, cfg)
    sums, scal = snapshot_sums(snap, bridges, setup, cfg)
    return setup, finish_window(sums, 1, setup.grid.dx, setup.grid.periodic_x), scal


def interior(setup, w, f, cut=3.0):
    """Cells farther than the kernel's reach (cut w) from every wall."""
    g = setup.grid
    X, Z = np.meshgrid(g.x, g.z)
    e = (cut + 0.5) * w
    m = (X > g.x_lo + e) & (X < g.x_hi - e) & (Z > g.z_lo + e) & (Z < g.z_hi - e)
    assert m.sum() > 50
    return f[m]


@pytest.mark.parametrize("wall,cut,tol,reach", [("mirror", 3.0, 3e-3, 3.0), ("mirror", 6.0, 1e-6, 6.0),
                                                ("renormalise", 3.0, 3e-3, 6.0)])
def test_uniform_lattice_constant_density_away_from_walls(wall, cut, tol, reach):
    p = lattice(BOX, A)
    w = 1.0 * A
    cfg = CGConfig(width=w, nx=160, nz=60, cut=cut, wall=wall)
    setup, f, scal = fields_of(atoms_cols(p[:, 0], p[:, 1], p[:, 2], radius=R, density=RHO_S), cfg)
    phi_exact = (4 / 3 * np.pi * R ** 3) / A ** 3
    phi = interior(setup, w, f["solid_fraction"], reach)  # renormalised kernels reach 2 cut w
    np.testing.assert_allclose(phi, phi_exact, rtol=tol)
    np.testing.assert_allclose(interior(setup, w, f["rho"], reach), RHO_S * phi_exact, rtol=tol)
    # totals exact everywhere (walls included)
    g = setup.grid
    assert f["rho"].sum() * g.cell_volume == pytest.approx(scal["mass_total"], rel=1e-12)
    assert f["count"].sum() == len(p)


def test_mirror_wall_keeps_a_uniform_lattice_uniform_up_to_the_wall():
    p = lattice(BOX, A)  # cell-centred lattice: its mirror images continue it
    w = A
    cfg = CGConfig(width=w, nx=160, nz=64, cut=6.0, wall="mirror")
    setup, f, scal = fields_of(atoms_cols(p[:, 0], p[:, 1], p[:, 2], radius=R, density=RHO_S), cfg)
    phi_exact = (4 / 3 * np.pi * R ** 3) / A ** 3
    np.testing.assert_allclose(f["solid_fraction"], phi_exact, rtol=1e-6)
    assert f["rho"].sum() * setup.grid.cell_volume == pytest.approx(scal["mass_total"], rel=1e-12)


def test_linear_velocity_field_exact_vy_and_shear_rate():
    p = lattice(BOX, A)
    slope, offset = 3.0, 0.01  # 1/s, m/s
    w = A
    cfg = CGConfig(width=w, nx=160, nz=64, cut=6.0)
    setup, f, _ = fields_of(atoms_cols(p[:, 0], p[:, 1], p[:, 2], vy=slope * p[:, 0] + offset, radius=R), cfg)
    g = setup.grid
    X = np.broadcast_to(g.x, f["vy"].shape)
    np.testing.assert_allclose(interior(setup, w, f["vy"], 6.0), interior(setup, w, slope * X + offset, 6.0),
                               rtol=0, atol=1e-7 * abs(slope) * A)
    np.testing.assert_allclose(interior(setup, w, f["shear_rate"], 6.0), slope, rtol=1e-6)


def test_liquid_total_is_film_plus_share_with_pair_and_wall_bridges():
    rng = np.random.default_rng(3)
    n = 60
    pos = np.column_stack([rng.uniform(-0.019, 0.019, n), rng.uniform(0, 0.004, n), rng.uniform(0.0005, 0.0115, n)])
    film = rng.uniform(0, 1e-10, n)
    pairs = np.array([(i, (i + 1) % n) for i in range(0, n, 2)])
    vb = rng.uniform(1e-11, 5e-11, len(pairs))
    share = np.zeros(n)
    np.add.at(share, pairs[:, 0], 0.5 * vb)
    np.add.at(share, pairs[:, 1], 0.5 * vb)
    wall = rng.uniform(0, 2e-11, n) * (rng.random(n) < 0.3)  # wall bridges of some particles
    share += wall
    cols = atoms_cols(pos[:, 0], pos[:, 1], pos[:, 2], radius=R, film=film, share=share)
    pj = pos[pairs[:, 1]].copy()
    bcols = bridge_cols(pos[pairs[:, 0]], pj, pairs[:, 0] + 1, pairs[:, 1] + 1, vb)
    bsnap = snapshot(bcols, BOX, (False, True, False), kind="entries")
    cfg = CGConfig(width=A, nx=100, nz=40)
    setup, f, scal = fields_of(cols, cfg, bridges=bsnap)
    g = setup.grid
    total = film.sum() + share.sum()
    assert scal["liquid_total"] == pytest.approx(total, rel=1e-12)
    assert f["Q"].sum() * g.cell_volume == pytest.approx(total, rel=1e-9)
    assert f["Q_film"].sum() * g.cell_volume == pytest.approx(film.sum(), rel=1e-9)
    assert f["Q_bridge"].sum() * g.cell_volume == pytest.approx(vb.sum() + wall.sum(), rel=1e-9)
    assert scal["wall_bridge_total"] == pytest.approx(wall.sum(), rel=1e-6, abs=1e-20)


def test_half_cell_folds_mass_and_antisymmetric_velocity():
    p = lattice(BOX, A)
    vy = np.tanh(p[:, 0] / 0.004)  # odd in x
    cfg_full = CGConfig(width=A, nx=160, nz=48)
    cfg_half = CGConfig(width=A, nx=80, nz=48, half=True)
    cols = atoms_cols(p[:, 0], p[:, 1], p[:, 2], vy=vy, radius=R)
    sf, ff, _ = fields_of(cols, cfg_full)
    sh, fh, _ = fields_of(cols, cfg_half)
    assert sh.grid.x_lo == 0.0 and sh.grid.nx == 80
    assert fh["rho"].sum() * sh.grid.cell_volume == pytest.approx(ff["rho"].sum() * sf.grid.cell_volume, rel=1e-12)
    # away from the fold line and the wall the half-cell velocity is the full-cell one
    sel = (sh.grid.x > 4 * A) & (sh.grid.x < 0.02 - 4 * A)
    zsel = (sh.grid.z > 4 * A) & (sh.grid.z < 0.012 - 4 * A)
    np.testing.assert_allclose(fh["vy"][np.ix_(zsel, sel)], ff["vy"][np.ix_(zsel, np.r_[80:160][sel])], rtol=1e-9)


def test_types_selects_atoms():
    p = lattice(BOX, A)
    types = np.where(p[:, 0] < 0, 2, 1)
    cols = atoms_cols(p[:, 0], p[:, 1], p[:, 2], radius=R, types=types)
    setup, f, scal = fields_of(cols, CGConfig(width=A, nx=40, nz=20, types=(1,)))
    assert scal["n_atoms"] == np.count_nonzero(types == 1)


def test_types_with_bridges_keeps_the_selected_liquid_exact():
    from cg_synth import bridge_cols
    pos = np.array([[-0.005, 0.001, 0.004], [-0.004, 0.001, 0.004], [0.0, 0.001, 0.004], [0.001, 0.001, 0.004]])
    types = np.array([1, 1, 1, 2])
    vb = np.array([2e-11, 3e-11])  # bridge 1-2 (both type 1), bridge 3-4 (type 1 - type 2)
    share = np.array([1e-11, 1e-11, 1.5e-11, 1.5e-11])
    cols = atoms_cols(pos[:, 0], pos[:, 1], pos[:, 2], radius=R, film=1e-12, share=share, types=types)
    bsnap = snapshot(bridge_cols(pos[[0, 2]], pos[[1, 3]], [1, 3], [2, 4], vb), BOX, (False, True, False), kind="entries")
    setup, f, scal = fields_of(cols, CGConfig(width=A, nx=80, nz=32, types=(1,)), bridges=bsnap)
    expect = 3 * 1e-12 + share[:3].sum()
    assert f["Q"].sum() * setup.grid.cell_volume == pytest.approx(expect, rel=1e-12)
    assert scal["n_bridges"] == 1 and scal["bridge_total"] == pytest.approx(2e-11)
