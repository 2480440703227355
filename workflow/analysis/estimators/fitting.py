# SPDX-License-Identifier: GPL-2.0-or-later
"""One-parameter least-squares fit of C_liq with its uncertainty (shared by the estimators).

``residual(C) -> (nt, m)``: model minus data at every snapshot (rows) and observation
(columns).  C is found by a scan of ``n_grid`` log-spaced values in [c_lo, c_hi] and, for a
smooth objective, bounded Brent on log C between the scan's neighbours (else a parabola through
the scan's three best points).  Uncertainty = the larger of (a) the Gauss-Newton error
sqrt(s^2 / J^T J), J = dr/dC, s^2 the residual variance (smooth objectives only) and (b) the
standard deviation of the estimates over ``n_boot`` bootstrap resamples of the snapshots
(each refitted on a fine grid, parabola-refined), which also covers noise correlated inside
one snapshot.  The one fit engine of every C_liq in the project: the estimators' (and so the
calibration's) and the variants' (workflow.analysis.variants.fit_unit_solver).
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from workflow.records import FitResult

#: log-spaced values of the first scan over [c_lo, c_hi]
SCAN_POINTS = 241
#: Brent's tolerance on log C of the refinement between the scan's neighbours
BRENT_XATOL = 1e-7
#: a C within this factor of a bound is "at the bound" (the optimum may lie beyond it)
BOUND_FACTOR = 1.02
#: the bootstrap's fine grid: C / span .. C * span in this many log-spaced values (smooth objectives)
BOOTSTRAP_SPAN = 3.0
BOOTSTRAP_POINTS = 161
#: the Gauss-Newton error's central difference dr/dC takes steps of this fraction of C
JACOBIAN_STEP = 1e-4
#: a fit at the top of its range is retried with the range widened by this factor, at most this
#: many times in all (upper_bound_retry)
WIDEN_FACTOR = 10.0
WIDEN_TRIES = 3


def at_bound(C: float, c_lo: float, c_hi: float) -> bool:
    """C within BOUND_FACTOR of either bound of its search range."""
    return bool(C <= c_lo * BOUND_FACTOR or C >= c_hi / BOUND_FACTOR)


def at_top(C: float, is_at_bound: bool, c_hi: float) -> bool:
    return bool(is_at_bound and C >= c_hi / BOUND_FACTOR)


def upper_bound_retry(fit_at: Callable[[float], object], c_hi: float, top: Callable[[object, float], bool]):
    """(result, upper bound used) of ``fit_at(hi)``, hi = c_hi widened by WIDEN_FACTOR while
    ``top(result, hi)`` says the optimum sits at the top (WIDEN_TRIES fits at most)."""
    hi = c_hi
    for attempt in range(WIDEN_TRIES):
        out = fit_at(hi)
        if attempt == WIDEN_TRIES - 1 or not top(out, hi):
            return out, hi
        hi *= WIDEN_FACTOR


def sse_table(residual: Callable, C_values) -> np.ndarray:
    """(nC, nt) sum of squared residuals per snapshot."""
    rows = []
    for c in np.atleast_1d(C_values):
        r = residual(float(c))
        rows.append(np.einsum("ij,ij->i", r, r))
    return np.array(rows)


def _parabola(obj: np.ndarray, lgrid: np.ndarray, k: np.ndarray) -> np.ndarray:
    """log C at the vertex of the parabola through obj[.., k-1 : k+2] (k clipped inside)."""
    k = np.clip(k, 1, lgrid.size - 2)
    rows = np.arange(obj.shape[0])
    y0, y1, y2 = (obj[rows, k + d] for d in (-1, 0, 1))
    den = y0 - 2 * y1 + y2
    shift = np.where(den > 0, 0.5 * (y0 - y2) / np.where(den > 0, den, 1), 0.0)
    return lgrid[k] + np.clip(shift, -1, 1) * (lgrid[1] - lgrid[0])


def fit_scalar(residual: Callable, *, c_lo: float, c_hi: float, n_grid: int = SCAN_POINTS, n_boot: int = 200,
               smooth: bool = True, seed: int = 0, boot_span: float = BOOTSTRAP_SPAN,
               boot_points: int = BOOTSTRAP_POINTS) -> FitResult:
    """Least-squares C of ``residual`` (see the module docstring)."""
    from scipy.optimize import minimize_scalar

    grid = np.geomspace(c_lo, c_hi, n_grid)
    S = sse_table(residual, grid)                                   # (n_grid, nt)
    tot = S.sum(axis=1)
    k = int(np.argmin(tot))
    if smooth:
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        res = minimize_scalar(lambda lc: float(np.sum(residual(math.exp(lc)) ** 2)),
                              bounds=(math.log(a), math.log(b)), method="bounded", options={"xatol": BRENT_XATOL})
        C = float(math.exp(res.x))
    else:
        C = float(math.exp(_parabola(tot[None, :], np.log(grid), np.array([k]))[0]))
        C = min(max(C, c_lo), c_hi)
    bound = at_bound(C, c_lo, c_hi)
    r0 = residual(C)
    nt = r0.shape[0]
    r0 = r0.ravel()
    n = r0.size
    err_j = float("nan")
    if smooth:
        h = JACOBIAN_STEP * C
        J = ((residual(C + h) - residual(C - h)) / (2 * h)).ravel()
        s2 = float(r0 @ r0) / max(n - 1, 1)
        jj = float(J @ J)
        err_j = math.sqrt(s2 / jj) if jj > 0 else float("inf")
    err_b = float("nan")
    if nt >= 3 and n_boot > 0:
        if smooth:          # a fine grid around C (the objective is smooth and well-behaved)
            fine = C * np.geomspace(1 / boot_span, boot_span, boot_points)
            fine = fine[(fine >= c_lo) & (fine <= c_hi)]
            Sf = sse_table(residual, fine)
        else:               # the whole scan: an ill-conditioned objective may jump far
            fine, Sf = grid, S
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, nt, size=(n_boot, nt))
        w = np.zeros((n_boot, nt))
        np.add.at(w, (np.repeat(np.arange(n_boot), nt), idx.ravel()), 1.0)
        obj = w @ Sf.T
        est = np.exp(_parabola(obj, np.log(fine), np.argmin(obj, axis=1)))
        err_b = float(np.std(est, ddof=1))
    errs = [e for e in (err_j, err_b) if math.isfinite(e)]
    err = max(errs) if errs else float("nan")
    return FitResult(C=C, C_err=err, C_err_jacobian=err_j, C_err_bootstrap=err_b, rss=float(r0 @ r0), n_points=n,
                     n_snapshots=int(nt), rms_residual=math.sqrt(float(r0 @ r0) / n) if n else float("nan"),
                     at_bound=bound, bootstrap_samples=n_boot if math.isfinite(err_b) else 0)


def near(ctx, C: float, span: float = 4.0, n_grid: int = 41) -> dict:
    """Scan settings for a refit expected close to C (a conditioning variant of a smooth fit)."""
    return {"c_lo": max(ctx.c_lo, C / span), "c_hi": min(ctx.c_hi, C * span), "n_grid": n_grid}


# ---------------------------------------------------------------------------------------
# a law's second parameter: the profile of the misfit over it, C refitted at every value
#: the bootstrap's C grid around each profile value's own C (factor span, log-spaced points)
PROFILE_C_SPAN = 3.0
PROFILE_C_POINTS = 81


def fit_profile(residual_at: Callable, values, *, name: str, c_lo: float, c_hi: float, n_boot: int = 200,
                seed: int = 0) -> dict:
    """C and one more parameter v of a law, by the profile of the least-squares misfit over v.

    ``residual_at(v) -> residual(C) -> (nt, m)`` as for fit_scalar.  At each v of ``values``
    (ascending) C is fitted (fit_scalar, no bootstrap); the best v is the vertex of the parabola
    through the smallest misfit and its neighbours, and C is refitted there.  Errors and the
    correlation of (C, v) come from a bootstrap of the snapshots over the whole (v, C) table
    (each v on a fine C grid around its own C), as fit_scalar's bootstrap does for C alone.

    v is *not determined* when the smallest misfit sits at an end of ``values`` (the optimum may
    lie beyond the range searched) or when the bootstrap's 16-84 % interval of v reaches an end:
    then "determined" is False and "why" says which, and no value is given as the result.
    Returns {"name", "values", "C", "rss", "determined", "why", "v", "C_best", "fit" (FitResult
    at v), "v_err", "C_err", "correlation", "bootstrap_samples"}."""
    values = np.asarray(values, float)
    if values.size < 3 or np.any(np.diff(values) <= 0):
        raise ValueError(f"profile of {name}: give at least 3 ascending values")
    fits, tables, fines = [], [], []
    for v in values:
        res = residual_at(float(v))
        f = fit_scalar(res, c_lo=c_lo, c_hi=c_hi, n_boot=0)
        fits.append(f)
        fine = f.C * np.geomspace(1 / PROFILE_C_SPAN, PROFILE_C_SPAN, PROFILE_C_POINTS)
        fine = fine[(fine >= c_lo) & (fine <= c_hi)]
        fines.append(fine)
        tables.append(sse_table(res, fine))            # (nC, nt)
    rss = np.array([f.rss for f in fits])
    k = int(np.argmin(rss))
    out = {"name": name, "values": values.tolist(), "C": [f.C for f in fits], "rss": rss.tolist(),
           "determined": True, "why": "", "v": None, "C_best": None, "fit": None, "v_err": None, "C_err": None,
           "correlation": None, "bootstrap_samples": 0}
    if k in (0, values.size - 1):
        out.update(determined=False, why=f"the misfit is smallest at the end {values[k]:g} of the values searched "
                                         f"({values[0]:g} .. {values[-1]:g}): the optimum may lie beyond")
        return out
    # parabola through (k-1, k, k+1) in v (unequal spacing)
    x3, y3 = values[k - 1:k + 2], rss[k - 1:k + 2]
    a, b, _ = np.polyfit(x3, y3, 2)
    v_best = float(np.clip(-b / (2 * a), x3[0], x3[2])) if a > 0 else float(values[k])
    best = fit_scalar(residual_at(v_best), c_lo=c_lo, c_hi=c_hi, n_boot=0)
    out.update(v=v_best, C_best=best.C, fit=best)
    nt = tables[0].shape[1]
    if nt >= 3 and n_boot > 0:
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, nt, size=(n_boot, nt))
        w = np.zeros((n_boot, nt))
        np.add.at(w, (np.repeat(np.arange(n_boot), nt), idx.ravel()), 1.0)
        obj = np.stack([(w @ S.T).min(axis=1) for S in tables], axis=1)      # (n_boot, nv): best C per v
        arg_c = [np.argmin(w @ S.T, axis=1) for S in tables]
        kb = np.argmin(obj, axis=1)
        vb = values[kb].astype(float)
        inner = (kb > 0) & (kb < values.size - 1)
        for i in np.flatnonzero(inner):                 # parabola refinement of each resample's v
            kk = kb[i]
            a2, b2, _ = np.polyfit(values[kk - 1:kk + 2], obj[i, kk - 1:kk + 2], 2)
            if a2 > 0:
                vb[i] = float(np.clip(-b2 / (2 * a2), values[kk - 1], values[kk + 1]))
        cb = np.array([fines[kb[i]][arg_c[kb[i]][i]] for i in range(n_boot)])
        lo16, hi84 = np.percentile(vb, [16, 84])
        out.update(v_err=float(np.std(vb, ddof=1)), C_err=float(np.std(cb, ddof=1)),
                   correlation=float(np.corrcoef(vb, cb)[0, 1]) if np.std(vb) > 0 and np.std(cb) > 0 else 0.0,
                   bootstrap_samples=int(n_boot), v_interval_16_84=[float(lo16), float(hi84)])
        if lo16 <= values[0] or hi84 >= values[-1]:
            out.update(determined=False, why=f"the bootstrap's 16-84 % interval {lo16:.3g} .. {hi84:.3g} reaches an "
                                             f"end of the values searched ({values[0]:g} .. {values[-1]:g})")
    return out
