# SPDX-License-Identifier: GPL-2.0-or-later
"""drain: the liquid left in the band centre as a function of time.

D(t) = mean of Q/Q0 over the CG points with |x| < W(z)/sqrt(2) (inside the maximum of the
drift E(x) = (C/2) x exp(-x^2/W^2), docs/model.md §2: the part of the band the drift empties) and
margin <= z <= H - margin (1 d_p from plate and surface), for the DEM and for the
kernel-consistent continuum (estimators.model); C by least squares of D over the windows after
the initial one.  One number per window, so the noise of the field averages out and the
estimate leans on the drain rate only.  Conditioning: W(z) scaled by 1.1 / 0.9 in both the
continuum's gdot and the region.
"""
from __future__ import annotations

import math

import numpy as np

from continuum.grid import bulk_rows
from workflow.analysis.estimators.fitting import fit_scalar, near
from workflow.analysis.estimators.result import EstimatorResult, Unavailable, relative_change

SCALES = (1.1, 0.9)
#: the drain rate is resolved only when the fitted continuum's D(t) has done at most this
#: fraction of its whole drop by the first fitted window; beyond it the continuum sits at its
#: steady band-centre level (Q ~ 1/gdot, C-independent: docs/model.md §2) from the first window on,
#: and the fit matches that plateau's height instead of a rate (any larger C fits as well).
FIRST_WINDOW_FRACTION_MAX = 0.8


def rate_resolved(D_model) -> tuple[bool, float]:
    """(resolved, fraction of the model's drop D[0] - D[-1] done by the first window)."""
    D = np.asarray(D_model, float)
    drop = D[0] - D[-1]
    if not (len(D) > 2 and math.isfinite(drop) and drop > 0):
        return False, float("nan")
    frac = float((D[0] - D[1]) / drop)
    return frac <= FIRST_WINDOW_FRACTION_MAX, frac


#: the band-centre change that counts as migration: this many times the window-to-window scatter
DIRECTION_SIGMAS = 3.0


def direction(D) -> dict:
    """Which way the DEM's liquid migrates, from its band-centre liquid D(t) (Q/Q0 of each CG
    window, the first one the initial state): "outward" (the band drains, as the model's drift
    does, docs/model.md §2), "inward" (it wets: the model has no C_liq for that) or "none"
    (no change beyond DIRECTION_SIGMAS times the scatter).  The change is the mean of the last
    quarter of the windows minus the first; the scatter the standard deviation of the
    window-to-window differences over sqrt(2)."""
    D = np.asarray(D, float)
    if D.size < 3 or not np.all(np.isfinite(D)):
        return {"direction": "none", "change": None, "noise": None, "D_first": None, "D_last": None,
                "note": "fewer than 3 windows: no direction"}
    last = D[-max(1, D.size // 4):].mean()
    change = float(last - D[0])
    noise = float(np.std(np.diff(D[1:]), ddof=1) / math.sqrt(2)) if D.size > 3 else 0.0
    way = ("outward" if change < -DIRECTION_SIGMAS * noise else "inward" if change > DIRECTION_SIGMAS * noise
           else "none")
    return {"direction": way, "change": change, "noise": noise, "D_first": float(D[0]), "D_last": float(last),
            "note": f"band-centre Q/Q0 from {D[0]:.3g} to {last:.3g} (last quarter), scatter {noise:.2g}"}


def compaction(phi, Q, mask: np.ndarray) -> dict:
    """The band centre's solid fraction and saturation beside its liquid (docs/model.md §4): a
    band that compacts raises Q without any liquid moving, one that dilates lowers it.  phi, Q
    (nt, nz, nx) on the grid of ``mask``; first window against the mean of the last quarter, as
    `direction` compares D.  Empty when the fields hold no solid fraction."""
    if phi is None:
        return {}
    p = (phi * mask).sum(axis=(1, 2)) / mask.sum()
    q = (Q * mask).sum(axis=(1, 2)) / mask.sum()
    if p.size < 2 or not np.all(p > 0):
        return {}
    tail = slice(-max(1, p.size // 4), None)
    s = q / p
    way = direction(s / s[0])["direction"]   # the liquid per solid volume: migration without compaction
    return {"solid_fraction_first": float(p[0]), "solid_fraction_last": float(p[tail].mean()),
            "solid_fraction_change": float(p[tail].mean() - p[0]),
            "saturation_change_rel": float(s[tail].mean() / s[0] - 1.0), "saturation_direction": way,
            "solid_fraction": p.tolist()}


def centre_mask(x: np.ndarray, z: np.ndarray, W: np.ndarray, H: float, margin: float) -> np.ndarray:
    """(nz, nx) mask of the band centre |x| < W(z)/sqrt(2) on the rows margin <= z <= H - margin
    (x >= 0 the half-cell columns, W the band width on the rows z; one length unit)."""
    rows = bulk_rows(z, H, margin)
    return rows[:, None] & (x[None, :] < np.asarray(W, float)[:, None] / math.sqrt(2))


def region(ctx, factor: float = 1.0) -> np.ndarray:
    """(nz, nx) mask of the band centre on the DEM grid."""
    dem = ctx.dem
    mask = centre_mask(dem.x, dem.z, np.asarray(ctx.setup.W_at(dem.z), float) * factor, dem.H, ctx.margin)
    if not mask.any():
        raise Unavailable(f"{dem.paths['cg']}: drain: no CG point in the band centre |x| < W/sqrt(2) "
                          f"with {ctx.margin:g} <= z <= H - {ctx.margin:g} (grid too coarse or bed too shallow)")
    return mask


def curve(Q: np.ndarray, mask: np.ndarray, Q0: float) -> np.ndarray:
    """D(t) = mean of Q/Q0 over ``mask`` for Q (nt, nz, nx)."""
    return (Q * mask).sum(axis=(1, 2)) / mask.sum() / Q0


def residual_fn(ctx, factor: float = 1.0):
    dem = ctx.dem
    mask = region(ctx, factor)
    rows = np.flatnonzero(mask.any(axis=1))
    m = mask[rows]
    data = curve(dem.Q[:, rows, :], m, dem.Q0)
    model = ctx.model(factor)

    def residual(C):
        return (curve(model.predict(C, rows), m, dem.Q0) - data)[1:, None]
    return residual, data


def estimate(ctx) -> EstimatorResult:
    res, data = residual_fn(ctx)
    fit = fit_scalar(res, c_lo=ctx.c_lo, c_hi=ctx.c_hi, n_boot=ctx.n_boot)
    cond = {}
    for f in SCALES:
        alt = fit_scalar(residual_fn(ctx, f)[0], n_boot=0, **near(ctx, fit.C))
        cond[f"W*{f:g}"] = relative_change(alt.C, fit.C)
    k = ctx.to_paper
    model = [float(data[0])] + (res(fit.C)[:, 0] + data[1:]).tolist()
    ok, frac = rate_resolved(model)
    extras = {"fit": fit.as_dict(), "t": ctx.dem.t.tolist(), "D_dem": data.tolist(), "D_model": model,
              "region": f"|x| < W(z)/sqrt(2), {ctx.margin} <= z <= H - {ctx.margin}",
              "rate_resolved": ok, "first_window_fraction": frac}
    if not ok:
        extras["warning"] = (f"drain rate not resolved: the fitted continuum has done {frac:.0%} of its drop "
                             "by the first window and then sits at its C-independent plateau, so the fit "
                             "matches the plateau's height, not a rate; fit the transient with --t-range")
    return EstimatorResult(
        name="drain", C_liq=fit.C * k, C_liq_err=fit.C_err * k, conditioning=cond, extras=extras,
        method="least squares of the band-centre liquid D(t) = <Q/Q0> over |x| < W(z)/sqrt(2)")
