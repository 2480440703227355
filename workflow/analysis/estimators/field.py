# SPDX-License-Identifier: GPL-2.0-or-later
"""field: least squares of the whole coarse-grained liquid field (the default calibration).

Q/Q0 of the kernel-consistent continuum prediction (estimators.model) against the DEM's at
every CG point of the bulk (``margin`` = 1 d_p from the plate and the surface, every x of the
free half cell) and every CG window after the initial one.  Uncertainty: the larger of the
Gauss-Newton error and the bootstrap over windows (estimators.fitting).  Conditioning: the
fit redone with W(z) scaled by 1.1 and 0.9 (the continuum's gdot follows W).
"""
from __future__ import annotations

from workflow.analysis.continuum_setup import observation_mask
from workflow.analysis.estimators.fitting import fit_scalar, near
from workflow.analysis.estimators.result import EstimatorResult, relative_change

SCALES = (1.1, 0.9)


def residual_fn(ctx, factor: float = 1.0):
    dem = ctx.dem
    rows = observation_mask(dem, ctx.margin)
    data = dem.Q[1:][:, rows, :] / dem.Q0
    model = ctx.model(factor)

    def residual(C):
        return (model.predict(C, rows)[1:] / dem.Q0 - data).reshape(data.shape[0], -1)
    return residual


def estimate(ctx) -> EstimatorResult:
    fit = fit_scalar(residual_fn(ctx), c_lo=ctx.c_lo, c_hi=ctx.c_hi, n_boot=ctx.n_boot)
    cond = {}
    for f in SCALES:
        alt = fit_scalar(residual_fn(ctx, f), n_boot=0, **near(ctx, fit.C))
        cond[f"W*{f:g}"] = relative_change(alt.C, fit.C)
    k = ctx.to_paper
    return EstimatorResult(
        name="field", C_liq=fit.C * k, C_liq_err=fit.C_err * k, conditioning=cond,
        extras={"fit": fit.as_dict(), "fit_convention": ctx.setup.convention, "smoothed": ctx.smooth,
                "rms_residual_Q0": fit.rms_residual},
        method=("least squares of Q/Q0 over every bulk CG point and window, continuum "
                + ("coarse-grained with the CG kernel and window-averaged" if ctx.smooth else "regridded, unsmoothed")))
