# SPDX-License-Identifier: GPL-2.0-or-later
"""Analytical drift and diffusion solutions of the simplified model (docs/model.md §2 'Drift + diffusion').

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


def _diffusion_setup(x, W, C_liq, V, Q0, convention, Q_init, x_faces):
    """Cell data of the kernel solution: faces, start q, xi of faces/centres, sbar = dx/dxi."""
    x = np.asarray(x, dtype=float)
    if x_faces is None:
        mid = 0.5 * (x[1:] + x[:-1])
        x_faces = np.concatenate([[0.0], mid, [x[-1] + (x[-1] - mid[-1])]])
    x_faces = np.asarray(x_faces, dtype=float)
    if x_faces.shape != (x.size + 1,):
        raise ValueError(f"x_faces needs {x.size + 1} entries (one more than x), got {x_faces.shape}")
    q = np.full(x.size, float(Q0)) if Q_init is None else np.asarray(Q_init, dtype=float)
    if q.shape != x.shape:
        raise ValueError(f"Q_init needs one value per cell ({x.size}), got shape {q.shape}")
    xf = xi_of_x(x_faces, W, C_liq, V, convention)
    xc = xi_of_x(x, W, C_liq, V, convention)
    with np.errstate(invalid="ignore", divide="ignore"):
        sbar = np.diff(x_faces) / np.diff(xf)
    return q, xf, xc, sbar


def _frozen(q, out, xf, sbar):
    """Where xi overflows or s underflows the diffusion rate (~ s^2) is nil: Q stays Q_init."""
    frozen = ~np.isfinite(out) | ~np.isfinite(xf[1:]) | ~(sbar > 1e-300)
    return np.where(frozen, q, out)


# |z| beyond which 0.5 erfc(-z) is 0 or 1 to 0.5 erfc(9) = 2e-37 (below double rounding of any sum)
_KERNEL_CUTOFF = 9.0


def _banded_cdf_sum(alpha, beta, xf, r, dc, P):
    """S[k, i] = sum_j dc_j F((alpha_i + beta xf_j)/r_k), F(z) = erfc(-z)/2, beta = +-1, xf ascending.

    F is 1 (to 2e-37) for z > K and 0 for z < -K (K = _KERNEL_CUTOFF): those faces form a prefix
    and a suffix of j, summed exactly from the prefix sums P of dc (P[m] = sum_{j<m} dc_j); erfc
    is evaluated only on the band |z| < K, flattened over all (time, cell) rows at once.
    P[m] = c_{m-1} is taken from the cell values (not a cumsum: no rounding from far cells).
    """
    nt, nx, nf = r.size, alpha.size, xf.size
    A, R = alpha[None, :], r[:, None]
    if beta < 0:    # z decreasing in j: F = 1 below the band
        lo = np.searchsorted(xf, (A - _KERNEL_CUTOFF * R).ravel(), "left")
        hi = np.searchsorted(xf, (A + _KERNEL_CUTOFF * R).ravel(), "right")
        S = P[lo]
    else:           # z increasing in j: F = 1 above the band
        lo = np.searchsorted(xf, (-_KERNEL_CUTOFF * R - A).ravel(), "left")
        hi = np.searchsorted(xf, (_KERNEL_CUTOFF * R - A).ravel(), "right")
        S = P[-1] - P[hi]
    counts = hi - lo
    total = int(counts.sum())
    if total:
        rows = np.repeat(np.arange(nt * nx), counts)
        start = np.cumsum(counts) - counts
        j = np.arange(total) - np.repeat(start - lo, counts)
        z = (alpha[rows % nx] + beta * xf[j]) / r[rows // nx]
        S = S + np.bincount(rows, weights=dc[j] * (0.5 * special.erfc(-z)), minlength=nt * nx)
    return S.reshape(nt, nx)


def _cosine_series(xi_rows, xf, c, times, L):
    """Q'(xi, t) of the piecewise-constant start c_j on [xf_j, xf_j+1] (cut at L), no flux at 0 and L.

    Even periodic extension: Q' = sum_n A_n exp(-k_n^2 t) cos(k_n xi), k_n = n pi/L, exact
    for the reflections at 0 and L (all images); A_n from the cell integrals of cos in closed
    form.  Modes up to k^2 t_min = 40 (tail < e^-40 of the start's scale).  Returns (nt, nrows).
    """
    a, b = np.minimum(xf[:-1], L), np.minimum(xf[1:], L)
    keep = b > a                                       # cells beyond the cut: no mass
    a, b, c = a[keep], b[keep], c[keep]
    nmodes = int(np.ceil(np.sqrt(40.0 / times.min()) * L / np.pi)) + 1
    k = np.arange(nmodes) * (np.pi / L)
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    A = np.empty(nmodes)
    A[0] = np.dot(c, b - a) / L
    kk = k[1:, None]
    A[1:] = (4.0 / L) * ((np.cos(kk * mid) * np.sin(kk * half)) @ c) / k[1:]
    decay = np.exp(-np.outer(times, k * k)) * A
    return decay @ np.cos(np.outer(k, xi_rows))


def _time_groups(times, ratio=4.0):
    """Indices of the positive times in groups with t_max <= ratio t_min (sorted)."""
    order = np.argsort(times)
    groups, start = [], 0
    for m in range(1, order.size + 1):
        if m == order.size or times[order[m]] > ratio * times[order[start]]:
            groups.append(order[start:m])
            start = m
    return groups


def diffusion_solution(x, t, *, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, Q0=pr.Q0_PAPER,
                       convention="paper", Q_init=None, x_faces=None):
    """Q of the diffusion-only equation dQ'/dt = d2Q'/dxi2 at time(s) t, on cell centres x.

    t a scalar gives (nx,), an array of times gives (nt, nx).
    The start Q_init (array on the centres, default uniform Q0) is taken piecewise constant
    on the cells (faces x_faces, default midway, 0 and 2 x[-1] - x_faces[-2] at the ends);
    Q'(xi) = sum_j Q_j s̄_j int_cell [l(xi - xi') + l(xi + xi')] dxi' with the heat kernel
    l = (4 pi t)^-1/2 exp(-xi^2/4t) (reflection at xi = 0), s̄_j = dx_j / dxi_j, and
    Q_i = Q'(xi_i)/s̄_i (the cell value of s, so t -> 0 returns Q_init exactly).  At the outer
    end xi_L the mass that the kernel carries past the last face is reflected as well.

    Evaluation (same sums as diffusion_solution_direct, to ~1e-13 relative): the times are
    grouped so that t_max <= 4 t_min, r = sqrt(4 t_max).  Cells with xi <= 18 r (where the xi
    grid is dense) take the exact cosine series of the problem on [0, 36 r] with the start cut
    at 27 r (the cut and the reflection at 36 r are > 9 r away: < erfc(9)); if xi_L < 36 r the
    series on [0, xi_L] is used for all cells (it then reflects at xi_L exactly, all images).
    The other cells take the erfc sums by parts over the faces, evaluated only where
    |xi - xi'| < 9 r (elsewhere the kernel's cdf is 0 or 1 to 2e-37).
    """
    tt = np.asarray(t, dtype=float)
    if np.any(~np.isfinite(tt)) or np.any(tt < 0):
        raise ValueError(f"diffusion_solution needs finite times t >= 0, got {t!r}")
    q, xf, xc, sbar = _diffusion_setup(x, W, C_liq, V, Q0, convention, Q_init, x_faces)
    times = np.atleast_1d(tt).ravel()
    out = np.empty((times.size, q.size))
    out[times == 0] = q
    with np.errstate(invalid="ignore", over="ignore"):
        c = q * sbar                                  # initial density in xi (mass q_j dx_j)
    c = np.where(np.isfinite(c), c, 0.0)              # cells beyond the xi overflow: none
    dc = np.diff(c, prepend=0.0, append=0.0)          # dc_j = c_j - c_{j-1} on the faces
    P = np.concatenate([[0.0], c, [0.0]])            # P[m] = sum_{j<m} dc_j = c_{m-1}, exactly
    ok = np.isfinite(xc)
    xe = xf[-1]
    pos = np.flatnonzero(times > 0)
    for g in (pos[m] for m in _time_groups(times[pos])):
        tg = times[g]
        r = np.sqrt(4.0 * tg)
        rmax = r.max()
        S = np.full((g.size, q.size), np.nan)
        K = _KERNEL_CUTOFF
        if np.isfinite(xe) and xe <= 4.0 * K * rmax:   # whole domain: exact reflection at xi_L
            series, L, xfs = ok, xe, xf
        else:                                            # start cut at 3K r, reflection at 4K r
            series, L, xfs = ok & (xc <= 2.0 * K * rmax), 4.0 * K * rmax, np.minimum(xf, 3.0 * K * rmax)
        if series.any():
            S[:, series] = _cosine_series(xc[series], xfs, c, tg, L)
        rest = ok & ~series
        if rest.any():
            a = xc[rest]
            Sr = _banded_cdf_sum(a, -1.0, xf, r, dc, P) - _banded_cdf_sum(a, 1.0, xf, r, dc, P)
            if np.isfinite(xe):                       # image cells [2 xi_L - b_j, 2 xi_L - a_j]
                Sr -= _banded_cdf_sum(a - 2.0 * xe, 1.0, xf, r, dc, P)
            S[:, rest] = Sr
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            res = S / sbar
        out[g] = _frozen(q, res, xf, sbar)
    return out[0] if tt.ndim == 0 else out.reshape(tt.shape + (q.size,))


def diffusion_solution_direct(x, t, *, W, C_liq=pr.C_LIQ, V=pr.V_PAPER, Q0=pr.Q0_PAPER,
                              convention="paper", Q_init=None, x_faces=None):
    """Reference for diffusion_solution: the same kernel sums as dense (nx, nx + 1) erfc tables.

    One scalar time t; O(nx^2) erfc per time.  Kept to check the banded sums against.
    """
    q, xf, xc, sbar = _diffusion_setup(x, W, C_liq, V, Q0, convention, Q_init, x_faces)
    if t == 0:
        return q.copy()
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
            wall = cdf(XI - (2 * xe - xf[None, :]))  # image of cell j: [2 xe - b_j, 2 xe - a_j]
            w += wall[:, 1:] - wall[:, :-1]
    # initial density in xi of cell j: q_j sbar_j on [a_j, b_j] (keeps the cell's mass q_j dx_j)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        Qp = np.nansum(w * (q * sbar)[None, :], axis=1)
        out = Qp / sbar  # back-transform with the same cell value of s (exact at t -> 0)
    return _frozen(q, out, xf, sbar)
