# SPDX-License-Identifier: GPL-2.0-or-later
"""Time integrators for the linear FV systems dQ/dt = M Q (M columns sum to zero).

* ``ThetaTridiag`` / ``theta_integrate``: the paper's theta-weighted (Patankar) scheme
  (I - f dt M) Q^{n+1} = (I + (1-f) dt M) Q^n, f = 1/2 by default, one tridiagonal solve per
  direction (dimension-split for the 2D model: an x sweep then a z sweep, order alternated
  every step).  Positivity needs every explicit diagonal 1 + (1-f) dt M_PP >= 0; when it is
  violated the step is sub-divided (and the result says so) or refused.
* ``trbdf2_integrate``: the fast scheme.  TR-BDF2 (gamma = 2 - sqrt 2; L-stable, second
  order; both stages use the same matrix I - (gamma/2) h M), an embedded third-order error
  estimate filtered through the same factorisation, and step sizes restricted to a ladder
  h0 r^k (r = 8, h0 = t_end / r^m, positions counted in integers) so there is one sparse LU
  per distinct step size and the final time is hit exactly.  Other output times use the
  cubic Hermite interpolant of the step that brackets them (mass-conserving as well).
  Steps whose error estimate exceeds 1 or that produce a negative value are rejected.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack


@dataclass
class IntegrationInfo:
    steps: int = 0
    substeps: int = 1
    rejected: int = 0
    factorisations: int = 0
    warnings: list = field(default_factory=list)
    extra: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------------------
# theta scheme on tridiagonal operators
class ThetaTridiag:
    """One theta step of a tridiagonal operator (lower, diag, upper) at step ``dt``.

    The implicit matrix A = I - f dt M is solved, when possible, through its symmetric form
    D A D^-1 (M = C L diag(gdot) is similar to a symmetric matrix; D from the ratios of the
    off-diagonals, reset at decoupled line breaks) with LAPACK's SPD tridiagonal pttrf/pttrs,
    about twice as fast as the general gttrs; otherwise (e.g. gdot = 0 somewhere) gttrf/gttrs.
    """

    def __init__(self, lower, diag, upper, dt: float, f: float):
        self.dt, self.f = dt, f
        a = (1.0 - f) * dt
        self.bl, self.bd, self.bu = a * lower, 1.0 + a * diag, a * upper
        al, ad, au = -f * dt * lower, 1.0 - f * dt * diag, -f * dt * upper
        self._sym = self._symmetrise(al, ad, au)
        if self._sym is None:
            dl, d, du, du2, ipiv, info = lapack.dgttrf(al, ad, au)
            if info != 0:
                raise np.linalg.LinAlgError(f"tridiagonal factorisation failed (info={info})")
            self._lu = (dl, d, du, du2, ipiv)

    @staticmethod
    def _symmetrise(al, ad, au):
        both_zero = (al == 0.0) & (au == 0.0)
        same_sign = ((al < 0.0) & (au < 0.0)) | ((al > 0.0) & (au > 0.0))
        if np.any(~same_sign & ~both_zero) or np.any(ad <= 0.0):
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            logr = np.where(both_zero, 0.0, 0.5 * (np.log(np.abs(au)) - np.log(np.abs(al))))
        logd = np.concatenate([[0.0], np.cumsum(logr)])
        # restart the scaling in every decoupled segment so it cannot overflow
        start = np.concatenate([[0], np.flatnonzero(both_zero) + 1])
        seg_start = np.zeros(logd.size, dtype=int)
        seg_start[start] = start
        seg_start = np.maximum.accumulate(seg_start)
        logd = logd - logd[seg_start]
        if not np.all(np.abs(logd) < 600.0):
            return None
        D = np.exp(logd)
        e = au * D[:-1] / D[1:]
        dfac, efac, info = lapack.dpttrf(ad.copy(), e.copy())
        if info != 0:
            return None
        return D, dfac, efac

    def step(self, q: np.ndarray) -> np.ndarray:
        rhs = self.bd * q
        rhs[1:] += self.bl * q[:-1]
        rhs[:-1] += self.bu * q[1:]
        if self._sym is not None:
            D, dfac, efac = self._sym
            y, info = lapack.dpttrs(dfac, efac, D * rhs)
            return y / D
        x, info = lapack.dgttrs(*self._lu, rhs)
        return x


def tridiagonals(M: sp.spmatrix):
    """(lower, diag, upper) of a tridiagonal sparse matrix."""
    M = sp.dia_matrix(M)
    return M.diagonal(-1).copy(), M.diagonal(0).copy(), M.diagonal(1).copy()


def positivity_number(diag: np.ndarray, dt: float, f: float) -> float:
    """max over cells of (1-f) dt (-M_PP): the explicit part is positive iff this is <= 1."""
    return float((1.0 - f) * dt * np.max(-diag)) if diag.size else 0.0


@dataclass
class SplitOperator:
    """Tridiagonal pieces of M, each (lower, diag, upper, layout).

    layout None: tridiagonal in the state's own (row-major) order; layout (nz, nx): tridiagonal
    in the transposed order (a sweep along z of a row-major (nz, nx) field).
    """
    parts: list


def _theta_substeps(diagonals, dt: float, f: float, on_violation: str, label: str, condition: str):
    """Check (f, dt), then the positivity number max (1-f) dt |M_PP| of the theta scheme over the
    given operator diagonals; returns (info, sub-step h).  Above 1 the scheme is refused
    (on_violation="refuse") or sub-stepped with ceil(number) equal steps, saying so in info.warnings."""
    if not 0.0 <= f <= 1.0:
        raise ValueError(f"theta weight f must be in [0, 1], got {f}")
    if not dt > 0:
        raise ValueError(f"time step dt must be positive, got {dt}")
    info = IntegrationInfo()
    pos = max(positivity_number(d, dt, f) for d in diagonals)
    info.extra["positivity_number"] = pos
    nsub = 1
    if pos > 1.0 + 1e-12:
        if on_violation == "refuse":
            raise ValueError(
                f"{label} at dt={dt:g} violates positivity: {condition} = "
                f"{pos:.3g} > 1; reduce dt below {dt / pos:.3g} or use on_violation='substep'")
        nsub = int(math.ceil(pos - 1e-12))
        info.warnings.append(f"{label} at dt={dt:g}: positivity number {pos:.3g} > 1, "
                             f"sub-stepping with {nsub} steps of {dt / nsub:.3g}")
    info.substeps = nsub
    return info, dt / nsub


def theta_integrate(split: SplitOperator, q0: np.ndarray, times, dt: float, f: float = 0.5,
                    on_violation: str = "substep"):
    """Integrate with the (dimension-split) theta scheme; returns (Q at times, info)."""
    info, h = _theta_substeps([d for (_, d, _, _) in split.parts], dt, f, on_violation,
                              f"theta scheme (f={f})", "(1-f) dt C_liq gdot_P n_P/h^2")
    steppers: dict = {}

    def make(hh):
        key = float(hh)
        if key not in steppers:
            steppers[key] = [ThetaTridiag(l, d, u, hh, f) for (l, d, u, _) in split.parts]
            info.factorisations += len(split.parts)
        return steppers[key]

    perms = [p for (_, _, _, p) in split.parts]
    q = np.array(q0, dtype=float).ravel().copy()
    out = []
    t = 0.0
    parity = 0

    def advance(q, hh, nsteps, parity):
        st = make(hh)
        order = list(range(len(st)))
        for _ in range(nsteps):
            seq = order if parity % 2 == 0 else order[::-1]
            for i in seq:
                if perms[i] is None:
                    q = st[i].step(q)
                else:
                    nz, nx = perms[i]  # sweep along z: work on the transposed (nx, nz) layout
                    q = st[i].step(q.reshape(nz, nx).T.ravel()).reshape(nx, nz).T.ravel()
            parity += 1
        return q, parity

    for t_out in times:
        span = t_out - t
        n_exact = span / h
        n_full = int(math.floor(n_exact + 1e-9))
        q, parity = advance(q, h, n_full, parity)
        info.steps += n_full
        rem = span - n_full * h
        if rem > 1e-9 * h:
            q, parity = advance(q, rem, 1, parity)
            info.steps += 1
        t = t_out
        out.append(q.copy())
    return np.array(out), info


def theta_integrate_sparse(M: sp.spmatrix, q0: np.ndarray, times, dt: float, f: float = 0.5,
                           on_violation: str = "substep"):
    """Unsplit theta scheme on any conservative sparse M (one sparse LU per step size)."""
    M = sp.csr_matrix(M)
    I = sp.identity(M.shape[0], format="csr")
    info, h = _theta_substeps([M.diagonal()], dt, f, on_violation,
                              f"theta scheme (f={f}, unsplit)", "(1-f) dt |M_PP|")
    cache: dict = {}

    def stepper(hh):
        if hh not in cache:
            cache[hh] = (_factor(I - (f * hh) * M), (I + ((1.0 - f) * hh) * M).tocsr())
            info.factorisations += 1
        return cache[hh]

    q = np.array(q0, dtype=float).ravel().copy()
    out, t = [], 0.0
    for t_out in times:
        span = t_out - t
        n_full = int(math.floor(span / h + 1e-9))
        F, B = stepper(h)
        for _ in range(n_full):
            q = F.solve(B @ q)
        rem = span - n_full * h
        if rem > 1e-9 * h:
            F2, B2 = stepper(rem)
            q = F2.solve(B2 @ q)
            n_full += 1
        info.steps += n_full
        t = t_out
        out.append(q.copy())
    return np.array(out), info


# ----------------------------------------------------------------------------------------
# TR-BDF2 with dyadic step ladder
GAMMA = 2.0 - math.sqrt(2.0)
D_COEF = GAMMA / 2.0               # diagonal of both implicit stages
W_COEF = (1.0 - D_COEF) / 2.0      # b = [w, w, d]
_C = np.array([0.0, GAMMA, 1.0])
_A = np.array([[0.0, 0.0, 0.0], [D_COEF, D_COEF, 0.0], [W_COEF, W_COEF, D_COEF]])
# embedded weights of order 3 for linear problems: bh.1 = 1, bh.c = 1/2, bh.(A c) = 1/6
_BHAT = np.linalg.solve(np.vstack([np.ones(3), _C, _A @ _C]), np.array([1.0, 0.5, 1.0 / 6.0]))
_ERRW = np.array([W_COEF, W_COEF, D_COEF]) - _BHAT


def _trbdf2_step(M, F, q, h):
    fq = M @ q
    y2 = F.solve(q + (D_COEF * h) * fq)
    return F.solve(q + (W_COEF * h) * (fq + M @ y2))


def _exact_substeps(M, I, q, span, info, depth=0):
    """TR-BDF2 from q over ``span`` in 2^depth equal steps until the result is non-negative."""
    n = 2 ** depth
    h = span / n
    F = _factor(I - (D_COEF * h) * M)
    info.factorisations += 1
    y = q
    for _ in range(n):
        y = _trbdf2_step(M, F, y, h)
    if y.min() < 0.0 and depth < 12:
        return _exact_substeps(M, I, q, span, info, depth + 1)
    return y


def _factor(A):
    return spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options=dict(SymmetricMode=True))


def trbdf2_integrate(M: sp.spmatrix, q0: np.ndarray, times, *, rtol: float = 1e-4,
                     atol: float | None = None, h_init: float | None = None,
                     max_steps: int = 100000, max_growth: int = 2, ratio: int = 8):
    """Adaptive TR-BDF2 for dQ/dt = M Q; returns (Q at times, info).

    rtol/atol: tolerances of the RMS error norm of the filtered local error estimate.
    h_init: first step (default 0.1, snapped to the ladder t_end/ratio^m; rejected steps go lower).
    """
    M = sp.csr_matrix(M)
    n = M.shape[0]
    I = sp.identity(n, format="csr")
    q = np.array(q0, dtype=float).ravel().copy()
    times = np.asarray(times, dtype=float)
    info = IntegrationInfo()
    t_end = float(times.max()) if times.size else 0.0
    scale = float(np.max(np.abs(q))) if q.size else 0.0
    if atol is None:
        atol = rtol * scale + 1e-300
    out = [None] * times.size
    for i, tt in enumerate(times):
        if tt <= 0.0:
            out[i] = q.copy()
    if t_end <= 0.0:
        return np.array(out), info
    if h_init is None:
        h_init = 0.1
    h_init = min(h_init, t_end)
    # integer positions in units of h0 = t_end / ratio^m = t_end / 2^96 (exact integer arithmetic)
    m = 96 // int(math.log2(ratio))
    h0 = t_end / ratio ** m
    k_start = max(0, int(round(math.log(h_init / h0, ratio))))
    info.extra.update(h0=h0 * ratio ** k_start)
    lus: dict = {}

    def lu(k):
        if k not in lus:
            lus[k] = _factor(I - (D_COEF * h0 * ratio ** k) * M)
            info.factorisations += 1
        return lus[k]

    pos = 0          # position in units of h0
    k = k_start      # current ladder level
    total = ratio ** m
    fq = M @ q
    pending = [i for i, tt in enumerate(times) if 0.0 < tt]
    neg_warned = False
    while pos < total:
        if info.steps + info.rejected > max_steps:
            raise RuntimeError(f"TR-BDF2: more than {max_steps} steps; tolerance too tight?")
        # the current level, lowered if the step would pass t_end
        kk = k
        while kk > 0 and pos + ratio ** kk > total:
            kk -= 1
        h = h0 * ratio ** kk
        F = lu(kk)
        y2 = F.solve(q + (D_COEF * h) * fq)
        f2 = M @ y2
        y3 = F.solve(q + (W_COEF * h) * (fq + f2))
        f3 = M @ y3
        est = F.solve(h * (_ERRW[0] * fq + _ERRW[1] * f2 + _ERRW[2] * f3))
        wt = atol + rtol * np.maximum(np.abs(q), np.abs(y3))
        err = float(np.sqrt(np.mean((est / wt) ** 2)))
        negative = bool(y3.size) and float(y3.min()) < -1e-12 * max(scale, 1e-300)
        if (err > 1.0 or negative) and kk > 0:
            info.rejected += 1
            fac = 0.9 * err ** (-1.0 / 3.0) if err > 1.0 else 0.5
            k = max(0, kk - max(1, int(math.ceil(-math.log(fac, ratio)))))
            continue
        if err > 1.0 and not neg_warned:
            info.warnings.append(f"TR-BDF2: error estimate {err:.3g} > 1 at the smallest step "
                                 f"{h0:.3g}")
            neg_warned = True
        if negative and not neg_warned:
            info.warnings.append("TR-BDF2: negative values at the smallest ladder step "
                                 f"(min {y3.min():.3g}); reduce dt")
            neg_warned = True
        t0, t1 = pos * h0, (pos + ratio ** kk) * h0
        # dense output for requested times inside (t0, t1]
        still = []
        for i in pending:
            tt = times[i]
            if abs(tt - t1) <= 1e-12 * t1:
                out[i] = y3.copy()
            elif tt < t1:
                th = (tt - t0) / h  # cubic Hermite on (t0, t1): third order, conserves mass
                h00 = 2 * th ** 3 - 3 * th ** 2 + 1
                h10 = th ** 3 - 2 * th ** 2 + th
                h01 = -2 * th ** 3 + 3 * th ** 2
                h11 = th ** 3 - th ** 2
                yi = h00 * q + (h10 * h) * fq + h01 * y3 + (h11 * h) * f3
                if yi.size and yi.min() < 0.0 <= q.min():
                    # the interpolant undershoots: take exact TR-BDF2 step(s) from t0 instead
                    yi = _exact_substeps(M, I, q, tt - t0, info)
                out[i] = yi
            else:
                still.append(i)
        pending = still
        q, fq = y3, f3
        pos += ratio ** kk
        info.steps += 1
        info.extra["h_max"] = max(info.extra.get("h_max", 0.0), h)
        # controller (order-3 estimate): grow by at most max_growth levels, shrink on large error
        fac = 0.9 * (max(err, 1e-12) ** (-1.0 / 3.0))
        k = kk + min(max_growth, int(math.floor(math.log(fac, ratio)))) if fac >= 1.0 else max(0, kk - 1)
    for i in pending:
        out[i] = q.copy()
    info.extra["levels_used"] = sorted(k - k_start for k in lus)
    return np.array(out), info
