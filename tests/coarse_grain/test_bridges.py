# SPDX-License-Identifier: GPL-2.0-or-later
"""Liquid bridges: branch vectors across periodic boundaries, the line integral, column maps."""
import numpy as np
import pytest

from cg_synth import atoms_cols, bridge_cols, snapshot
from coarse_grain.bridges import BridgeColumns, gauss_legendre_points, read_bridges, unwrap
from coarse_grain.dump_reader import DumpFormatError
from coarse_grain.fields import CGConfig, make_setup, snapshot_sums
from coarse_grain.pipeline import finish_window

BOX = np.array([(-0.01, 0.01), (0.0, 0.004), (0.0, 0.01)])
D = 1.0e-3


def run(atoms, bridges, cfg, periodic):
    a = snapshot(atoms, BOX, periodic)
    b = snapshot(bridges, BOX, periodic, kind="entries")
    setup = make_setup(a, cfg)
    sums, scal = snapshot_sums(a, b, setup, cfg)
    return setup, finish_window(sums, 1, setup.grid.dx, setup.grid.periodic_x), scal


def test_unwrap_takes_the_short_way():
    pi = np.array([[-0.0099, 0.0001, 0.005]])
    pj = np.array([[0.0099, 0.0039, 0.005]])  # really 0.2 mm away across x and y
    out = unwrap(pi, pj, BOX, (True, True, False))
    np.testing.assert_allclose(out - pi, [[-0.0002, -0.0002, 0.0]], atol=1e-15)
    out = unwrap(pi, pj, BOX, (False, False, False))
    np.testing.assert_array_equal(out, pj)


@pytest.mark.parametrize("periodic", [(True, True, False), (False, True, False)])
def test_bridge_across_the_periodic_boundary_conserves_liquid(periodic):
    # two touching particles on either side of the x (and y) boundary; bridge volume vb
    xi, xj = -0.01 + 0.45 * D, 0.01 - 0.45 * D
    if not periodic[0]:
        xi, xj = -0.45 * D, 0.45 * D  # the same pair in the middle (no x boundary in between)
    pos = np.array([[xi, 0.0002, 0.005], [xj, 0.0038, 0.005]])
    vb, film = 3e-11, 1e-11
    atoms = atoms_cols(pos[:, 0], pos[:, 1], pos[:, 2], radius=D / 2, film=film, share=0.5 * vb)
    bridges = bridge_cols(pos[0], pos[1], [1], [2], [vb])
    cfg = CGConfig(width=D, nx=80, nz=40)
    setup, f, scal = run(atoms, bridges, cfg, periodic)
    g = setup.grid
    assert f["Q_bridge"].sum() * g.cell_volume == pytest.approx(vb, rel=1e-12)
    assert f["Q"].sum() * g.cell_volume == pytest.approx(vb + 2 * film, rel=1e-12)
    assert scal["wall_bridge_total"] == pytest.approx(0.0, abs=1e-25)
    prof = f["Q_bridge"].sum(axis=0)
    if periodic[0]:
        # the bridge sits on the boundary: liquid at both ends of x, none in the middle
        assert prof[:10].sum() + prof[-10:].sum() > 0.9 * prof.sum()
        assert prof[30:50].sum() == 0.0
        np.testing.assert_allclose(prof, prof[::-1], rtol=1e-9, atol=1e-12 * prof.max())
    else:
        assert prof[30:50].sum() > 0.5 * prof.sum()


@pytest.mark.parametrize("cut,tol3", [(6.0, 5e-4), (3.0, 5e-3)])
def test_line_integral_converges_with_gauss_legendre_points(cut, tol3):
    # a 1.7 d_p branch vector (beyond contact), kernel std 1 d_p; reference: 32 points
    pos = np.array([[-0.0006, 0.001, 0.004], [0.0006, 0.001, 0.0052]])
    atoms = atoms_cols(pos[:, 0], pos[:, 1], pos[:, 2], radius=0.6e-3, share=0.5e-11)
    bridges = bridge_cols(pos[0], pos[1], [1], [2], [1e-11])
    q = lambda n: run(atoms, bridges, CGConfig(width=D, nx=80, nz=40, n_gl=n, cut=cut),  # noqa: E731
                      (True, True, False))[1]["Q_bridge"]
    ref = q(32)
    errs = [np.abs(q(n) - ref).max() / ref.max() for n in (1, 2, 3, 4)]
    assert errs[0] > errs[1] > errs[2] > errs[3]
    assert errs[2] < tol3
    if cut == 6.0:  # smooth kernel: spectral convergence (the 3 w cut limits it to ~1e-3)
        assert errs[3] < 1e-5


def test_gauss_legendre_points_lie_on_the_segment_and_carry_the_volume():
    from coarse_grain.bridges import Bridges
    b = Bridges(np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 2.0, 3.0]]), np.array([1]), np.array([2]),
                np.array([5.0]))
    pts, vol = gauss_legendre_points(b, 4)
    assert vol.sum() == pytest.approx(5.0)
    s = pts[:, 0]
    np.testing.assert_allclose(pts, s[:, None] * np.array([1.0, 2.0, 3.0]), atol=1e-15)
    assert np.all((s > 0) & (s < 1))


def test_bridge_column_map_parse_and_errors():
    c = BridgeColumns.parse("vb=12, idi=8")
    assert (c.vb, c.idi, c.xi) == (12, 8, 1)
    with pytest.raises(ValueError, match="unknown key 'foo'"):
        BridgeColumns.parse("foo=3")
    with pytest.raises(ValueError, match="column of 'vb' must be an integer"):
        BridgeColumns.parse("vb=x")
    with pytest.raises(ValueError, match=">= 1"):
        BridgeColumns.parse("vb=0")
    snap = snapshot(bridge_cols([0, 0, 0], [1e-3, 0, 0], [1], [2], [1e-12]), BOX, kind="entries", path="b.txt")
    with pytest.raises(DumpFormatError, match=r"b.txt: snapshot at timestep 0.*needs column 12 but the dump has 10"):
        read_bridges(snap, c)


def test_bridge_of_an_unknown_atom_is_an_error():
    pos = np.array([[0.0, 0.001, 0.004], [0.001, 0.001, 0.004]])
    atoms = atoms_cols(pos[:, 0], pos[:, 1], pos[:, 2], radius=0.5e-3, share=1e-12)
    bridges = bridge_cols(pos[0], pos[1], [1], [7], [1e-12])
    with pytest.raises(DumpFormatError, match="bridge of atom id 7"):
        run(atoms, bridges, CGConfig(width=D, nx=20, nz=10), (True, True, False))
