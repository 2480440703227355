"""Analytical drift and diffusion solutions of the simplified model (MODEL.md 'Drift + diffusion').

Profile gdot = k (V/W) exp(-(x/W)^2) (2.2), k = sqrt(2/pi) ("paper") or 1/sqrt(pi) ("erf").
s(x) = sqrt(C_liq gdot) = a exp(-x^2/(2W^2)), a = sqrt(C_liq k V/W).

* transform (6.1)/(6.2): xi(x) = int_0^x dx'/s = (W sqrt(2)/a)(sqrt(pi)/2) erfi(x/(sqrt2 W)),
  Q' = s Q; inverse by safeguarded Newton.
* drift alone dQ/dt = -d(E Q)/dx, E = -(C_liq/2) dgdot/dx = (C/2) x exp(-x^2/W^2) with
  C = 2 C_liq k V / W^3 (= 2 C_liq V W^-3 sqrt(2/pi) for the paper profile); characteristics
  A(x) = Ei(x^2/W^2)/C, x0 = W sqrt(Ei^-1(Ei(x^2/W^2) - C t)), Q = Q_init(x0) E(x0)/E(x).
* diffusion alone dQ'/dt = d2Q'/dxi2: heat-kernel convolution in xi with reflection at xi = 0.
"""
from __future__ import annotations

import numpy as np
from scipy import special

from continuum import profiles as pr

EULER_GAMMA = 0.5772156649015329


def _amp(W, C_liq, V, convention):
    return np.sqrt(C_liq * pr.prefactor(convention) * V / W)


def drift_constant(W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """C = 2 C_liq k V / W^3 (so that E = (C/2) x exp(-x^2/W^2), A = Ei(x^2/W^2)/C)."""
    return 2.0 * C_liq * pr.prefactor(convention) * V / W ** 3


def drift_velocity(x, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """E(x) = -(C_liq/2) dgdot/dx = (C/2) x exp(-x^2/W^2) (drift in x; argmax at W/sqrt2)."""
    x = np.asarray(x, dtype=float)
    return 0.5 * drift_constant(W, C_liq, V, convention) * x * np.exp(-(x / W) ** 2)


def sqrt_cg(x, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """s(x) = sqrt(C_liq gdot(x))."""
    x = np.asarray(x, dtype=float)
    return _amp(W, C_liq, V, convention) * np.exp(-0.5 * (x / W) ** 2)


def drift_coefficient(x, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """D' = -d s/dx = (x/W^2) s(x) (6.4)."""
    x = np.asarray(x, dtype=float)
    return x / W ** 2 * sqrt_cg(x, W, C_liq, V, convention)


def xi_of_x(x, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """xi(x) = int_0^x dx'/sqrt(C_liq gdot) (6.1), closed form via erfi."""
    x = np.asarray(x, dtype=float)
    y = x / (np.sqrt(2.0) * W)
    erfi = 2.0 / np.sqrt(np.pi) * special.dawsn(y) * np.exp(y * y)
    return W * np.sqrt(2.0) / _amp(W, C_liq, V, convention) * (np.sqrt(np.pi) / 2.0) * erfi


def x_of_xi(xi, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper", iters=200):
    """Inverse of (6.1) by Newton on log-scale with bisection safeguard (vectorised)."""
    xi = np.asarray(xi, dtype=float)
    if np.any(xi < 0):
        raise ValueError("xi must be >= 0")
    a = _amp(W, C_liq, V, convention)
    # bracket: xi(x) >= x/a (integrand >= 1/a); xi grows like exp(x^2/2W^2)
    lo = np.zeros_like(xi)
    # xi ~ (W/(a sqrt2)) e^(y^2)/y for large y = x/(sqrt2 W): start near sqrt(ln(a xi / W))
    hi = np.sqrt(2.0) * W * (1.0 + np.sqrt(np.log1p(a * xi / W)))
    while True:
        with np.errstate(over="ignore"):
            bad = xi_of_x(hi, W, C_liq, V, convention) < xi
        if not bad.any():
            break
        hi = np.where(bad, 1.5 * hi, hi)
    x = 0.5 * (lo + hi)
    for _ in range(iters):
        with np.errstate(over="ignore", invalid="ignore"):
            F = xi_of_x(x, W, C_liq, V, convention) - xi
        lo = np.where(F < 0, x, lo)
        hi = np.where(F >= 0, x, hi)
        xn = x - F * sqrt_cg(x, W, C_liq, V, convention)  # dxi/dx = 1/s
        x = np.where((xn > lo) & (xn < hi), xn, 0.5 * (lo + hi))
        if np.all((np.abs(F) <= 1e-13 * np.maximum(xi, 1e-300)) | (hi - lo <= 1e-14 * hi)):
            break
    return x


def q_prime(x, Q, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """Q' = sqrt(C_liq gdot) Q (6.2)."""
    return sqrt_cg(x, W, C_liq, V, convention) * np.asarray(Q, dtype=float)


def q_from_prime(x, Qp, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """Inverse of (6.2): Q = Q'/sqrt(C_liq gdot)."""
    return np.asarray(Qp, dtype=float) / sqrt_cg(x, W, C_liq, V, convention)


def peclet(x, W):
    """Local Peclet number Pe = D'(xi) xi = 2 y F(y), y = x/(sqrt2 W), F = Dawson function.

    Independent of C_liq, V and the prefactor convention.
    """
    y = np.asarray(x, dtype=float) / (np.sqrt(2.0) * W)
    return 2.0 * y * special.dawsn(y)


def ei_inverse(target, upper=None, iters=100):
    """y > 0 with Ei(y) = target, vectorised Newton in u = ln y.

    F(u) = Ei(e^u) - target is increasing and convex (F' = exp(e^u)), so Newton started to
    the right of the root decreases monotonically onto it.  Starting points on the right:
    u = target - gamma for target < -1 (Ei(y) >= gamma + ln y), ln(ln T + ln ln T + 2) for
    T > 2, ln 4 otherwise, and ``upper`` (a known u >= the root) when it is smaller.
    """
    T = np.asarray(target, dtype=float)
    Tb = np.maximum(T, 3.0)
    u = np.where(T < -1.0, T - EULER_GAMMA,
                 np.where(T > 2.0, np.log(np.log(Tb) + np.log(np.log(Tb)) + 2.0), np.log(4.0)))
    if upper is not None:
        u = np.minimum(u, upper)
    shape = u.shape
    u, Tf = u.ravel().copy(), np.broadcast_to(T, shape).ravel()
    act = np.flatnonzero(Tf > -700.0)          # below: y = e^(T - gamma) to double precision
    u[Tf <= -700.0] = Tf[Tf <= -700.0] - EULER_GAMMA
    for _ in range(iters):
        uu, TT = u[act], Tf[act]
        y = np.exp(uu)
        F = special.expi(y) - TT
        du = F / np.exp(y)
        un = uu - du
        u[act] = un
        done = (np.abs(du) <= 4e-16 * np.maximum(1.0, np.abs(uu))) | (F <= 0.0)
        act = act[~done]
        if act.size == 0:
            break
    return np.exp(u.reshape(shape))


def characteristic_foot(x, t, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, convention="paper"):
    """x0(t, x) = W sqrt(Ei^-1(Ei(x^2/W^2) - C t)): where the drift characteristic through x started."""
    x = np.asarray(x, dtype=float)
    C = drift_constant(W, C_liq, V, convention)
    y = (x / W) ** 2
    shift = C * np.asarray(t, dtype=float)
    y, shift = np.broadcast_arrays(y, shift)
    # far from the band the foot moves by d = C t y e^-y << y: one Newton step from y is exact
    with np.errstate(over="ignore"):
        d = shift * y * np.exp(-y)
    far = d < 1e-9 * y
    y0 = np.where(far, y - d, 0.0)
    near = ~far
    if near.any():
        yn = y[near]
        y0[near] = ei_inverse(special.expi(yn) - shift[near], upper=np.log(yn))
    return W * np.sqrt(y0)


def drift_solution(x, t, *, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, Q0=pr.Q0_PAPER, convention="paper",
                   Q_init=None):
    """Q of the drift-only equation at time(s) t, x > 0 (array); t an array gives (nt, nx).

    Uniform start Q0: Q = Q0 (x0/x) exp((x^2 - x0^2)/W^2).  Q_init: callable Q_init(x0) for
    another start (e.g. np.interp over a simplified-model state): Q = Q_init(x0) E(x0)/E(x).
    """
    x = np.asarray(x, dtype=float)
    if np.any(x <= 0):
        raise ValueError("drift_solution needs x > 0 (E(0) = 0)")
    tt = np.asarray(t, dtype=float)
    if np.any(tt < 0):
        raise ValueError("drift_solution needs t >= 0")
    if tt.ndim:  # several times at once: result (nt, nx)
        X, T = x[None, :], tt[:, None]
    else:
        X, T = x, tt
    x0 = characteristic_foot(X, T, W, C_liq, V, convention)
    ratio = np.where(T > 0, (x0 / X) * np.exp((X ** 2 - x0 ** 2) / W ** 2), 1.0)
    q0 = Q0 if Q_init is None else np.asarray(Q_init(x0), dtype=float)
    return q0 * ratio


def drift_peak_estimate(t, *, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, Q0=pr.Q0_PAPER, convention="paper"):
    """x_e(t) = A^-1(t + A(x_e^0)), x_e^0 = W/sqrt2 (argmax E): Ei(x_e^2/W^2) = C t + Ei(1/2)."""
    t = np.asarray(t, dtype=float)
    C = drift_constant(W, C_liq, V, convention)
    return W * np.sqrt(ei_inverse(C * t + special.expi(0.5)))


def diffusion_solution(x, t, *, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, Q0=pr.Q0_PAPER,
                       convention="paper", Q_init=None, x_faces=None):
    """Q of the diffusion-only equation dQ'/dt = d2Q'/dxi2 at time t, on cell centres x.

    The start Q_init (array on the centres, default uniform Q0) is taken piecewise constant
    on the cells (faces x_faces, default midway, 0 and 2 x[-1] - x_faces[-2] at the ends);
    Q'(xi) = sum_j Q_j s̄_j int_cell [l(xi - xi') + l(xi + xi')] dxi' with the heat kernel
    l = (4 pi t)^-1/2 exp(-xi^2/4t) (reflection at xi = 0), s̄_j = dx_j / dxi_j, and
    Q_i = Q'(xi_i)/s̄_i (the cell value of s, so t -> 0 returns Q_init exactly).  At the outer
    end the mass that the kernel carries past the last face is reflected as well.
    """
    x = np.asarray(x, dtype=float)
    if x_faces is None:
        mid = 0.5 * (x[1:] + x[:-1])
        x_faces = np.concatenate([[0.0], mid, [x[-1] + (x[-1] - mid[-1])]])
    x_faces = np.asarray(x_faces, dtype=float)
    q = np.full(x.size, float(Q0)) if Q_init is None else np.asarray(Q_init, dtype=float)
    if t == 0:
        return q.copy()
    xf = xi_of_x(x_faces, W, C_liq, V, convention)
    xc = xi_of_x(x, W, C_liq, V, convention)
    sbar = np.diff(x_faces) / np.diff(xf)
    r = np.sqrt(4.0 * t)

    def cdf(u):  # int_-inf^u l
        return 0.5 * special.erfc(-u / r)

    xe = xf[-1]
    XI = xc[:, None]
    # cell integrals of the kernel from one cdf evaluation per face: direct, image at xi = 0,
    # and (only where it can matter) the image at the wall xi_L
    with np.errstate(invalid="ignore"):
        direct = cdf(XI - xf[None, :])
        w = direct[:, :-1] - direct[:, 1:]
        image = cdf(XI + xf[None, :])
        w += image[:, 1:] - image[:, :-1]
        if np.isfinite(xe) and np.any((2 * xe - xc[np.isfinite(xc)] - xe) < 40.0 * r):
            wall = cdf(XI - (2 * xe - xf[None, :]))
            w += wall[:, :-1] - wall[:, 1:]
    # initial density in xi of cell j: q_j sbar_j on [a_j, b_j] (keeps the cell's mass q_j dx_j)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        Qp = np.nansum(w * (q * sbar)[None, :], axis=1)
        out = Qp / sbar  # back-transform with the same cell value of s (exact at t -> 0)
    # where xi overflows or s underflows the diffusion rate (~ s^2) is nil: Q stays Q_init
    frozen = ~np.isfinite(out) | ~np.isfinite(xf[1:]) | ~(sbar > 1e-300)
    return np.where(frozen, q, out)
