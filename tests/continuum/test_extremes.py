# SPDX-License-Identifier: GPL-2.0-or-later
"""Stability at the extremes: every case stays positive, bounded and conservative, or is refused clearly."""
import warnings

import numpy as np
import pytest

from continuum import profiles as pr
from continuum.solvers import ContinuumWarning, solve_full, solve_simplified

Q0 = 6.9e-3


def check_ok(r, q0=Q0, bound_rtol=1e-9):
    """positive, conservative, and bounded by the maximum principle of u = gdot Q."""
    assert np.all(np.isfinite(r.Q))
    assert r.Q.min() >= 0.0
    assert np.abs(r.mass - r.mass[0]).max() <= 1e-12 * max(r.mass[0], 1e-300)
    if q0 > 0:
        u, u0 = r.gdot * r.Q, r.gdot * q0
        assert u.max() <= u0.max() * (1 + bound_rtol)
        assert u.min() >= u0.min() * (1 - bound_rtol)


def dt_for_cfl(cfl, W=3.0, nx=100, Lx=30.0, C=3.099):
    """dt giving CFL = C gdot_max dt / dx^2 (gdot_max on the first cell centre)."""
    dx = Lx / nx
    return cfl * dx ** 2 / (C * pr.shear_rate(0.5 * dx, W))


@pytest.mark.parametrize("cfl", [0.1, 1.0, 10.0, 100.0])
def test_implicit_theta_f1_any_cfl(cfl):
    dt = dt_for_cfl(cfl)
    r = solve_simplified(times=[50 * dt], W=3.0, nx=100, scheme="paper", f=1.0, dt=dt)
    assert r.info["cfl"] == pytest.approx(cfl, rel=1e-9)
    assert r.info["substeps"] == 1
    check_ok(r)


@pytest.mark.parametrize("cfl", [0.1, 1.0, 10.0, 100.0])
def test_fast_scheme_any_first_step_cfl(cfl):
    r = solve_simplified(times=[1.0, 72.0], W=3.0, nx=100, dt=dt_for_cfl(cfl))
    check_ok(r, bound_rtol=1e-3)
    ref = solve_simplified(times=[1.0, 72.0], W=3.0, nx=100, rtol=1e-7)
    assert np.allclose(r.Q, ref.Q, rtol=1e-2)


def test_crank_nicolson_above_positivity_limit_substeps_or_refuses():
    dt = dt_for_cfl(10.0)
    with pytest.warns(ContinuumWarning, match="sub-stepping"):
        r = solve_simplified(times=[20 * dt], W=3.0, nx=100, scheme="paper", dt=dt)
    assert r.info["substeps"] == 10
    check_ok(r)
    with pytest.raises(ValueError, match="violates positivity"):
        solve_simplified(times=[dt], W=3.0, nx=100, scheme="paper", dt=dt, on_violation="refuse")


def test_paper_grid_positivity_holds_at_paper_dt_for_split_sweeps():
    r = solve_full(times=[5e-4], scheme="paper", nx=400, nz=100)
    assert r.info["substeps"] == 1 and r.info["warnings"] == []
    check_ok(r)


@pytest.mark.parametrize("W", [0.2, 10.0])
@pytest.mark.parametrize("scheme", ["fast", "paper"])
def test_extreme_band_widths_warn_and_stay_sane(W, scheme):
    kw = dict(times=[0.5, 5.0], W=W, nx=100, scheme=scheme, dt=None if scheme == "fast" else 1e-3)
    if W < 1:   # 0.67 cells per W
        with pytest.warns(ContinuumWarning, match="under-resolved"):
            r = solve_simplified(**kw)
    else:       # 33 cells per W, gdot(L/2)/gdot(0) = e^-9: no warning
        with warnings.catch_warnings():
            warnings.simplefilter("error", ContinuumWarning)
            r = solve_simplified(**kw)
        with pytest.warns(ContinuumWarning, match="truncates"):
            solve_simplified(**{**kw, "Lx": 20.0})
    check_ok(r, bound_rtol=1e-3 if scheme == "fast" else 1e-9)


def test_well_resolved_band_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", ContinuumWarning)
        solve_simplified(times=[1.0], W=3.0, nx=400)


@pytest.mark.parametrize("scheme", ["fast", "paper"])
def test_hundredfold_C_liq(scheme):
    r = solve_simplified(times=[0.1, 1.0], W=3.0, nx=100, C_liq=309.9, scheme=scheme,
                         dt=None if scheme == "fast" else 1e-3)
    check_ok(r, bound_rtol=1e-3 if scheme == "fast" else 1e-9)
    if scheme == "paper":
        assert r.info["substeps"] > 1


def test_dry_and_very_wet_starts():
    r0 = solve_full(times=[1.0, 10.0], nx=40, nz=10, Q0=0.0)
    assert np.all(r0.Q == 0.0) and np.all(r0.mass == 0.0)
    from continuum.features import peak_location
    assert np.all(np.isnan(peak_location(r0.x, r0.Q, 0.0)))
    r3 = solve_full(times=[1.0, 10.0], nx=40, nz=10, Q0=0.3)
    check_ok(r3, q0=0.3, bound_rtol=1e-3)
    rs = solve_full(times=[1.0, 10.0], nx=40, nz=10, Q0=Q0)
    assert np.allclose(r3.Q / 0.3, rs.Q / Q0, rtol=1e-10)     # the model is linear in Q


@pytest.mark.parametrize("model", ["simplified", "full"])
def test_long_time_approaches_steady_state(model):
    """The steady state of (3.1)/(5.1) with no flux is gdot Q = u* uniform, Q_ss = u*/gdot with
    u* = M / sum(1/gdot) (the same liquid M).  Its distance D = sum gdot (Q - Q_ss)^2 is the
    Lyapunov functional of C lap(gdot Q) (dD/dt = -2 C sum |grad(gdot Q)|^2 <= 0, zero only at
    the steady state): it falls at every output time, by two decades from t = 72 to 1e4 (as 1/t:
    the far field, where gdot is tiny, fills slowly), and in the simplified model gdot Q is then
    uniform over the band (gdot >= 1 % of its peak) to 1e-3."""
    kw = dict(times=[72.0, 1e3, 1e4], nx=60)
    r = solve_simplified(W=3.0, **kw) if model == "simplified" else solve_full(nz=8, **kw)
    check_ok(r, bound_rtol=1e-3)
    g = np.broadcast_to(r.gdot, r.Q.shape[1:])
    M = r.Q.reshape(len(r.t), -1).sum(axis=1)
    u_star = M / np.sum(1.0 / g)
    D = np.array([np.sum(g * (q - us / g) ** 2) for q, us in zip(r.Q, u_star)])
    assert np.all(np.diff(D) < 0), D
    assert D[-1] < 0.02 * D[0], D
    if model == "simplified":
        band = g >= 0.01 * g.max()
        u = g[band] * r.Q[-1][band]
        assert (u.max() - u.min()) / u.max() < 1e-3


@pytest.mark.parametrize("nx", [25, 1600])
def test_grid_extremes(nx):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ContinuumWarning)
        r = solve_simplified(times=[1.0, 72.0], W=3.0, nx=nx)
        check_ok(r, bound_rtol=1e-3)
        rp = solve_simplified(times=[0.2], W=3.0, nx=nx, scheme="paper", dt=1e-3)
        check_ok(rp)
        rf = solve_full(times=[5.0], nx=nx if nx < 100 else 400, nz=25)
        check_ok(rf, bound_rtol=1e-3)


@pytest.mark.parametrize("kwargs,match", [
    (dict(nx=1), "nx"), (dict(nx=-5), "nx"), (dict(times=[-1.0]), "times"), (dict(times=[2.0, 1.0]), "increasing"),
    (dict(W=0.0), "W"), (dict(W=-1.0), "W"), (dict(scheme="magic"), "scheme"), (dict(C_liq=0.0), "C_liq"),
    (dict(Q0=-1.0), "Q0"), (dict(gdot=np.ones(7), W=None), "gdot"), (dict(Q_init=-np.ones(50)), "Q_init"),
    (dict(dt=-1e-3), "dt"), (dict(convention="wrong"), "convention"), (dict(W=None), "W"),
])
def test_bad_input_is_refused_with_a_clear_message(kwargs, match):
    base = dict(times=[1.0], W=3.0, nx=50)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        solve_simplified(**base)


def test_bad_full_input():
    with pytest.raises(ValueError, match="nz"):
        solve_full(times=[1.0], nz=0)
    with pytest.raises(ValueError, match="gdot has shape"):
        solve_full(times=[1.0], nx=10, nz=4, gdot=np.ones((3, 10)))
