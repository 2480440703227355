# SPDX-License-Identifier: GPL-2.0-or-later
"""Analytical drift/diffusion split (docs/model.md §2 'Drift + diffusion') against numerics of each split equation."""
import numpy as np
import pytest
from scipy import special

from continuum import analytic as an
from continuum import grid as fv
from continuum.features import accumulated_liquid, peak_location
from continuum.schemes import trbdf2_integrate
from continuum.solvers import solve_simplified

Q0, W = 6.9e-3, 3.0


def test_ei_inverse_round_trip_over_many_decades():
    T = np.concatenate([-np.logspace(2, -3, 30), [0.0], np.logspace(-3, 6, 40)])
    y = an.ei_inverse(T)
    assert np.all(y > 0)
    assert np.allclose(special.expi(y), T, rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("convention", ["paper", "erf"])
def test_xi_transform_both_ways(convention):
    x = np.linspace(0.0, 30.0, 3001)
    xi = an.xi_of_x(x, W, convention=convention)
    assert xi[0] == 0 and np.all(np.diff(xi) > 0)
    assert np.allclose(an.x_of_xi(xi, W, convention=convention), x, rtol=1e-10, atol=1e-10)
    s = an.sqrt_cg(x, W, convention=convention)
    # d xi/dx = 1/sqrt(C_liq gdot) (6.1)
    mid = 0.5 * (x[1:] + x[:-1])
    assert np.allclose(np.diff(xi) / np.diff(x), 1 / an.sqrt_cg(mid, W, convention=convention), rtol=1e-4)
    Q = Q0 * (1 + np.sin(x))
    assert np.allclose(an.q_from_prime(x, an.q_prime(x, Q, W), W), Q)  # (6.2) both ways
    assert np.allclose(an.q_prime(x, Q, W), s * Q) or convention == "erf"


def test_drift_coefficient_and_peclet():
    x = np.linspace(0.0, 15.0, 15001)
    s = an.sqrt_cg(x, W)
    assert np.allclose(an.drift_coefficient(x, W)[1:-1], -np.gradient(s, x)[1:-1], atol=1e-6)  # D' = -ds/dx (6.4)
    pe = an.drift_coefficient(x, W) * an.xi_of_x(x, W)                                 # Pe = D' xi
    assert np.allclose(pe, an.peclet(x, W), rtol=1e-10, atol=1e-14)
    # the formula's values at x_c = 4.5, 6, 8 (W = 3); the paper quotes 0.5, 1, 1.3
    assert an.peclet(np.array([4.5, 6.0, 8.0]), 3.0) == pytest.approx([1.128, 1.280, 1.230], abs=2e-3)
    # drift velocity E = D' s = -(C_liq/2) dgdot/dx, maximal at W/sqrt2
    E = an.drift_velocity(x, W)
    assert np.allclose(E, an.drift_coefficient(x, W) * s, rtol=1e-12)
    assert x[np.argmax(E)] == pytest.approx(W / np.sqrt(2), abs=2e-3)


def _upwind_drift(n, times):
    g = fv.Grid1D(n, 30.0)
    M = fv.drift_operator_1d(an.drift_velocity(g.faces, W), g.h)
    Q, _ = trbdf2_integrate(M, np.full(n, Q0), times, rtol=1e-7)
    return g, Q


def test_analytic_drift_matches_fine_upwind_numerics():
    times = [1.0, 10.0, 72.0]
    g, Qn = _upwind_drift(4000, times)
    Qa = an.drift_solution(g.centres, np.array(times), W=W)
    xn, xa = peak_location(g.centres, Qn, Q0), peak_location(g.centres, Qa, Q0)
    assert np.allclose(xn, xa, rtol=5e-4)

    def w1(Qa_, Qn_, h):  # L1 distance of the cumulative liquid (robust to the steep drift front)
        return np.abs(np.cumsum(Qa_ - Qn_, axis=-1)).sum(axis=-1) * h * h / (Qa_.sum(axis=-1) * h)

    d = w1(Qa, Qn, g.h)
    assert np.all(d < [0.001, 0.005, 0.05]), d  # in d_p: mean displacement of the liquid
    # first-order upwind converges towards the closed form (error ~ h)
    g2, Qc = _upwind_drift(1000, [10.0])
    d2 = w1(an.drift_solution(g2.centres, 10.0, W=W), Qc[0], g2.h)
    assert 2.5 < d2 / d[1] < 6, (d2, d[1])
    # and the closed form conserves mass (quadrature on the fine grid)
    assert np.allclose(Qa.sum(axis=1) * g.h, Q0 * 30.0, rtol=2e-3)


def test_drift_peak_estimate_bounds():
    t = np.array([0.5, 2.0, 10.0, 72.0])
    x = (np.arange(2000) + 0.5) * 30 / 2000
    xc = peak_location(x, an.drift_solution(x, t, W=W), Q0)
    xe = an.drift_peak_estimate(t, W=W)
    assert np.all(xe <= xc)
    assert np.all(np.sqrt(1.5) * W <= xe[1:])  # x_e starts at W/sqrt2 < x_c^0, passes it early
    assert an.drift_peak_estimate(0.0, W=W) == pytest.approx(W / np.sqrt(2))
    # x_e(t) follows the characteristic of E from W/sqrt2: dx/dt = E(x)
    dt = 1e-4
    v = (an.drift_peak_estimate(5.0 + dt, W=W) - an.drift_peak_estimate(5.0 - dt, W=W)) / (2 * dt)
    assert v == pytest.approx(float(an.drift_velocity(an.drift_peak_estimate(5.0, W=W), W)), rel=1e-5)


def _diffusion_numerics(n, times, Q_init=None):
    g = fv.Grid1D(n, 30.0)
    M = fv.diffusion_operator_1d(an.sqrt_cg(g.centres, W), an.sqrt_cg(g.faces, W), g.h)
    q0 = np.full(n, Q0) if Q_init is None else Q_init
    Q, _ = trbdf2_integrate(M, q0, times, rtol=1e-7)
    return g, Q


def test_diffusion_kernel_matches_numerics():
    times = [0.5, 5.0, 72.0]
    g, Qn = _diffusion_numerics(800, times)
    for i, t in enumerate(times):
        Qa = an.diffusion_solution(g.centres, t, W=W)
        assert np.abs(Qa - Qn[i]).max() / Qn[i].max() < 2e-3
        assert peak_location(g.centres, Qa, Q0) == pytest.approx(peak_location(g.centres, Qn[i], Q0), rel=1e-3)
        assert Qa.sum() == pytest.approx(Qn[i].sum(), rel=1e-3)


def test_diffusion_kernel_from_a_given_state():
    g = fv.Grid1D(800, 30.0)
    q = Q0 * (1 + np.exp(-((g.centres - 6.0) / 1.0) ** 2))
    _, Qn = _diffusion_numerics(800, [2.0], Q_init=q)
    Qa = an.diffusion_solution(g.centres, 2.0, W=W, Q_init=q)
    assert np.abs(Qa - Qn[0]).max() / Qn[0].max() < 3e-3


def test_additivity_of_peak_velocity_and_accumulated_liquid():
    """From the same simplified state, v_c and Delta phi of drift + diffusion add up (short Delta t)."""
    from continuum.split import additivity
    n, t = 1600, 5.0
    base = solve_simplified(times=[t], W=W, nx=n, rtol=1e-8)
    c = additivity(base.x, base.Q[0], W=W, dt=0.02)
    assert c.v_c["sum"] == pytest.approx(c.v_c["simplified"], rel=0.05)
    assert c.dphi["sum"] == pytest.approx(c.dphi["simplified"], rel=0.05)
    # drift always dries the band (eta > 0); here diffusion wets it (eta < 0)
    assert c.eta["drift"] > 0 and c.eta["diffusion"] < 0
    # over the paper's Delta t = 0.72 the split over-predicts Delta phi
    c72 = additivity(base.x, base.Q[0], W=W, dt=0.72)
    assert c72.dphi["sum"] > c72.dphi["simplified"]


@pytest.mark.parametrize("W_, Lx", [(3.0, 30.0), (1.0, 30.0), (8.0, 30.0)])
def test_diffusion_fast_sums_equal_the_direct_convolution(W_, Lx):
    """The banded/cosine-series evaluation against the dense erfc tables, times over 5 decades."""
    g = fv.Grid1D(120, Lx)
    q = Q0 * (1 + np.exp(-((g.centres - 6.0) / 1.0) ** 2))
    times = np.array([1e-3, 0.05, 0.72, 7.0, 72.0, 300.0])
    fast = an.diffusion_solution(g.centres, times, W=W_, Q_init=q)       # all times at once
    assert fast.shape == (times.size, g.n)
    for k, t in enumerate(times):
        direct = an.diffusion_solution_direct(g.centres, t, W=W_, Q_init=q)
        assert np.allclose(fast[k], direct, rtol=1e-11, atol=0), (t, np.abs(fast[k] / direct - 1).max())
        # one time alone (its own series domain) gives the same values
        assert np.allclose(an.diffusion_solution(g.centres, t, W=W_, Q_init=q), fast[k], rtol=1e-12, atol=0)
    assert np.array_equal(an.diffusion_solution(g.centres, np.array([0.0, 1.0]), W=W_, Q_init=q)[0], q)
    with pytest.raises(ValueError, match="t >= 0"):
        an.diffusion_solution(g.centres, -1.0, W=W_)


def test_diffusion_kernel_reflects_at_a_near_outer_wall():
    """Small domain in xi (W >> Lx): once the kernel reaches x = Lx the no-flux wall reflects
    the liquid (all images); the solution agrees with FV numerics and keeps the mass."""
    Wb, n, Lx = 30.0, 200, 10.0
    g = fv.Grid1D(n, Lx)
    q = Q0 * (1 + np.exp(-((g.centres - 5.0) / 1.0) ** 2))
    M = fv.diffusion_operator_1d(an.sqrt_cg(g.centres, Wb), an.sqrt_cg(g.faces, Wb), g.h)
    times = [0.3, 5.0, 72.0]                          # xi_L = 7.4: r = sqrt(4t) = 1.1, 4.5, 17
    Qn, _ = trbdf2_integrate(M, q, times, rtol=1e-8)
    Qa = an.diffusion_solution(g.centres, np.array(times), W=Wb, Q_init=q)
    for k in range(len(times)):
        assert np.abs(Qa[k] - Qn[k]).max() / Qn[k].max() < 2e-4
        assert Qa[k].sum() == pytest.approx(q.sum(), rel=1e-6)
    # at the shortest time a single image at the wall suffices: the direct sums agree
    assert np.allclose(Qa[0], an.diffusion_solution_direct(g.centres, 0.3, W=Wb, Q_init=q), rtol=1e-10)
