# SPDX-License-Identifier: GPL-2.0-or-later
"""Conservation, positivity, symmetry, convergence in space and time of the FV schemes."""
import numpy as np
import pytest

from continuum import profiles as pr
from continuum.features import peak_location
from continuum.solvers import solve_full, solve_simplified

Q0 = 6.9e-3


def rel_mass_drift(r):
    return np.abs(r.mass - r.mass[0]).max() / r.mass[0]


@pytest.mark.parametrize("scheme", ["fast", "paper"])
def test_full_model_conserves_mass_to_roundoff_and_stays_positive(scheme):
    r = solve_full(times=[0.0, 0.5, 2.0], nx=80, nz=20, scheme=scheme, dt=None if scheme == "fast" else 2e-3)
    assert r.mass[0] == pytest.approx(Q0 * 30 * 8, rel=1e-14)
    assert rel_mass_drift(r) < 1e-12
    assert r.Q.min() > 0
    assert not np.allclose(r.Q[-1], Q0)  # something happened


@pytest.mark.parametrize("scheme", ["fast", "paper"])
def test_simplified_conserves_mass_positive_and_max_principle(scheme):
    r = solve_simplified(times=[1.0, 10.0, 72.0], W=3.0, nx=200, scheme=scheme, dt=None if scheme == "fast" else 1e-3)
    assert rel_mass_drift(r) < 1e-12
    assert r.Q.min() > 0
    u = r.gdot * r.Q                # u = gdot Q obeys a maximum principle (du/dt = C gdot u'')
    u0 = r.gdot * Q0
    assert u.max() <= u0.max() * (1 + 1e-9) and u.min() >= u0.min() * (1 - 1e-9)


@pytest.mark.parametrize("scheme", ["fast", "paper"])
def test_mirror_symmetry_of_the_whole_cell(scheme):
    """Solve on the whole cell [-L, L] (as [0, 2L]): mirror symmetric, and its right half is the half cell."""
    n, L, W = 120, 15.0, 2.5
    x = (np.arange(2 * n) + 0.5) * (2 * L / (2 * n)) - L
    g = pr.shear_rate(x, W)
    kw = dict(times=[3.0], scheme=scheme, dt=None if scheme == "fast" else 2e-3)
    whole = solve_simplified(gdot=g, nx=2 * n, Lx=2 * L, **kw)
    half = solve_simplified(W=W, nx=n, Lx=L, **kw)
    Qw = whole.Q[-1]
    assert np.allclose(Qw, Qw[::-1], rtol=1e-6, atol=0)
    assert np.allclose(Qw[n:], half.Q[-1], rtol=1e-4 if scheme == "fast" else 1e-10)


def test_full_model_mirror_symmetry_2d():
    nx, nz, L = 60, 10, 15.0
    x = (np.arange(2 * nx) + 0.5) * (L / nx) - L
    z = (np.arange(nz) + 0.5) * 8.0 / nz
    g = pr.shear_rate(x[None, :], pr.band_width(z)[:, None])
    whole = solve_full(times=[2.0], nx=2 * nx, nz=nz, Lx=2 * L, gdot=g, scheme="paper", dt=2e-3)
    half = solve_full(times=[2.0], nx=nx, nz=nz, Lx=L, scheme="paper", dt=2e-3)
    Qw = whole.Q[-1]
    assert np.allclose(Qw, Qw[:, ::-1], rtol=1e-10, atol=0)
    assert np.allclose(Qw[:, nx:], half.Q[-1], rtol=1e-10)


def test_second_order_convergence_in_space():
    t, W = 2.0, 2.0
    ref = solve_simplified(times=[t], W=W, nx=1600, rtol=1e-9).Q[-1]
    errs = []
    ns = [50, 100, 200]
    for n in ns:
        q = solve_simplified(times=[t], W=W, nx=n, rtol=1e-9).Q[-1]
        r = ref.reshape(n, -1).mean(axis=1)        # cell averages of the fine solution
        errs.append(np.abs(q - r).sum() * 30.0 / n)
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.8), (errs, orders)


@pytest.mark.parametrize("f,order", [(0.5, 2.0), (1.0, 1.0)])
def test_time_step_convergence_of_theta_scheme(f, order):
    kw = dict(times=[1.0], W=3.0, nx=50, scheme="paper", f=f, on_violation="refuse")
    ref = solve_simplified(dt=1e-4, **kw).Q[-1]
    dts = [0.01, 0.005, 0.0025]
    errs = [np.abs(solve_simplified(dt=dt, **kw).Q[-1] - ref).max() for dt in dts]
    p = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(p - order) < 0.2), (errs, p)


def test_fast_scheme_error_falls_with_tolerance_and_matches_paper_scheme():
    kw = dict(times=[5.0], nx=60, nz=16)
    ref = solve_full(scheme="paper", dt=5e-4, **kw)
    k = [int(np.argmin(np.abs(ref.z - z))) for z in (3.6, 5.4)]
    xr = peak_location(ref.x, ref.Q[-1][k], Q0)
    errs = []
    for rtol in (1e-2, 1e-4, 1e-6):
        r = solve_full(rtol=rtol, **kw)
        errs.append(np.abs(r.Q[-1] - ref.Q[-1]).max())
        assert np.abs(peak_location(r.x, r.Q[-1][k], Q0) / xr - 1).max() < 1e-3
    assert errs[2] < errs[0]


def test_fast_scheme_hits_intermediate_times_consistently():
    a = solve_simplified(times=[7.3, 72.0], W=3.0, rtol=1e-6)
    b = solve_simplified(times=[7.3], W=3.0, rtol=1e-6)
    assert np.allclose(a.Q[0], b.Q[0], rtol=1e-4)
    assert abs(a.mass[0] / a.mass[1] - 1) < 1e-12


def test_unsplit_theta_scheme_agrees_with_split_and_substeps_on_the_paper_grid():
    kw = dict(times=[0.5], nx=60, nz=16, scheme="paper", dt=1e-3)
    split = solve_full(**kw)
    unsplit = solve_full(split=False, **kw)
    assert rel_mass_drift(unsplit) < 1e-12 and unsplit.Q.min() > 0
    assert np.abs(unsplit.Q - split.Q).max() < 1e-3 * Q0       # splitting error is small
    # on the paper grid at dt = 1e-4 the unsplit Crank-Nicolson step is not positive:
    # (1-f) dt C gdot (2/dx^2 + 2/dz^2) = 1.24 > 1, so it sub-steps (or refuses); the split sweeps are fine
    with pytest.warns(UserWarning, match="sub-stepping with 2 steps"):
        r = solve_full(times=[2e-4], scheme="paper", split=False)
    assert r.info["positivity_number"] == pytest.approx(1.2445, abs=1e-3) and r.info["substeps"] == 2
    with pytest.raises(ValueError, match="violates positivity"):
        solve_full(times=[1e-4], scheme="paper", split=False, on_violation="refuse")


def test_symmetrised_tridiagonal_solve_equals_general_solve():
    from continuum import grid as fv
    from continuum.schemes import ThetaTridiag, tridiagonals
    x = (np.arange(300) + 0.5) * 0.1
    g = pr.shear_rate(x, 1.5)                    # spans 1e-174 .. 12
    parts = tridiagonals(fv.operator_1d(g, 3.099, 0.1))
    sym = ThetaTridiag(*parts, 1e-2, 0.5)
    assert sym._sym is not None
    gen = ThetaTridiag(*parts, 1e-2, 0.5)
    gen._sym = None
    from scipy.linalg import lapack
    al, ad, au = -0.5e-2 * parts[0], 1 - 0.5e-2 * parts[1], -0.5e-2 * parts[2]
    dl, d, du, du2, ipiv, _ = lapack.dgttrf(al, ad, au)
    gen._lu = (dl, d, du, du2, ipiv)
    q = Q0 * (1 + np.sin(x))
    assert np.allclose(sym.step(q.copy()), gen.step(q.copy()), rtol=1e-12, atol=0)
    # a cell with gdot = 0 cannot be symmetrised: the general solver is used
    g0 = g.copy()
    g0[10] = 0.0
    assert ThetaTridiag(*tridiagonals(fv.operator_1d(g0, 3.099, 0.1)), 1e-2, 0.5)._sym is None
    r = solve_simplified(times=[1.0], gdot=g0, nx=300, scheme="paper", dt=1e-2)
    assert rel_mass_drift(r) < 1e-12 and r.Q.min() >= 0
