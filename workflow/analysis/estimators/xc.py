# SPDX-License-Identifier: GPL-2.0-or-later
"""xc: the paper's procedure - C fitted to the peak trajectories x_c(t) (docs/model.md eq. (4.1), §5).

x_c(t) = int x Qt dx / int Qt dx over the half cell, Qt = max(Q - (1 + eps) Q0_z, 0), at the
CG rows nearest 0.45 H and 0.675 H (the paper's z = 3.6 and 5.4 of H = 8), with Q0_z and eps_z
the mean and relative standard deviation of the row's initial state in the bulk (as
workflow.analysis.compare, the threshold the metrics use), for the DEM and for the
kernel-consistent continuum (estimators.model).  C minimises sum (x_c^cont - x_c^DEM)^2 over the
windows after the initial one and both heights; a window where the continuum has no liquid above
the threshold counts as a miss of L/2.  x_c is a thresholded centroid, so the objective is
piecewise smooth: C from a scan of 801 log-spaced values (parabola-refined), the error from the
bootstrap over windows on the same scan.  x_c depends on C only through about ln C (docs/model.md §5),
so the estimate is ill-conditioned; the conditioning entries show how much: W(z) scaled by
1.1 / 0.9, and the DEM's x_c shifted by +-0.3 d_p.
"""
from __future__ import annotations

import numpy as np

from workflow.analysis.compare import default_heights, features, nearest_rows, row_baseline
from workflow.records.heights import row_key
from workflow.analysis.estimators.fitting import fit_scalar
from workflow.analysis.estimators.result import EstimatorResult, Unavailable, relative_change

SCALES = (1.1, 0.9)
SHIFT = 0.3          # d_p
N_GRID = 801


def peak_data(ctx):
    """Rows, thresholds (q0, eps) per row and the DEM's x_c (nt, nrows)."""
    dem = ctx.dem
    rows = nearest_rows(dem.z, default_heights(dem.H))
    base = [row_baseline(dem.x, dem.Q[0, r], dem.Lx) for r in rows]
    xd = np.stack([features(dem.x, dem.Q[:, r], q0, eps)[0] for r, (q0, eps) in zip(rows, base)], axis=1)
    return rows, base, xd


def model_xc(model, C, rows, base, x):
    Q = model.predict(C, rows)
    return np.stack([features(x, Q[:, k], q0, eps)[0] for k, (q0, eps) in enumerate(base)], axis=1)


def residual_fn(ctx, factor: float = 1.0, shift: float = 0.0):
    dem = ctx.dem
    rows, base, xd = peak_data(ctx)
    target = xd[1:] + shift
    model = ctx.model(factor)

    def residual(C):
        xm = model_xc(model, C, rows, base, dem.x)[1:]
        r = np.where(np.isfinite(xm), xm - target, dem.Lx)     # no peak in the continuum: a miss of L/2
        return np.where(np.isfinite(target), r, 0.0)           # no peak in the DEM: not fitted
    return residual


def estimate(ctx) -> EstimatorResult:
    dem = ctx.dem
    rows, base, xd = peak_data(ctx)
    if not np.isfinite(xd[1:]).any():
        raise Unavailable(f"{dem.paths['cg']}: xc: the DEM's Q has no liquid above the threshold "
                          f"(1 + eps) Q0_z at either comparison height after the initial window")
    kw = dict(c_lo=ctx.c_lo, c_hi=ctx.c_hi, smooth=False, n_grid=N_GRID)
    fit = fit_scalar(residual_fn(ctx), n_boot=ctx.n_boot, **kw)
    cond = {}
    for f in SCALES:
        cond[f"W*{f:g}"] = relative_change(fit_scalar(residual_fn(ctx, f), n_boot=0, **kw).C, fit.C)
    for sgn, name in ((1, f"xc+{SHIFT:g}dp"), (-1, f"xc-{SHIFT:g}dp")):
        cond[name] = relative_change(fit_scalar(residual_fn(ctx, shift=sgn * SHIFT), n_boot=0, **kw).C, fit.C)
    k = ctx.to_paper
    model = ctx.model(1.0)
    xm = model_xc(model, fit.C, rows, base, dem.x)
    # the ln C dependence: x_c at the last window against C (paper convention)
    Cs = np.geomspace(ctx.c_lo, ctx.c_hi, 25)
    last = np.array([model_xc(model, c, rows, base, dem.x)[-1] for c in Cs])
    keys = [row_key(dem.z[r]) for r in rows]
    return EstimatorResult(
        name="xc", C_liq=fit.C * k, C_liq_err=fit.C_err * k, conditioning=cond,
        extras={"fit": fit.as_dict(), "t": dem.t.tolist(), "heights": [float(dem.z[r]) for r in rows],
                "x_c_dem": {key: xd[:, i].tolist() for i, key in enumerate(keys)},
                "x_c_model": {key: xm[:, i].tolist() for i, key in enumerate(keys)},
                "x_c_last_vs_C": {"C_liq": (Cs * k).tolist(), "t": float(dem.t[-1]),
                                  **{key: last[:, i].tolist() for i, key in enumerate(keys)}}},
        method="least squares of the thresholded centroid x_c(t) (4.1) at 0.45 H and 0.675 H")
