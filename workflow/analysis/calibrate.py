# SPDX-License-Identifier: GPL-2.0-or-later
"""Calibrate C_liq of the continuum model (docs/model.md eq. (3.1)) against a DEM run.

What is fitted, and why: C_liq is found by least squares of the continuum field Q(x, z, t)
against the coarse-grained DEM field at every snapshot after the start of shearing, at every
CG point of the bulk (1 d_p away from the bottom plate and the free surface), both divided by
Q0.  The whole field is used rather than x_c(t) at a few heights because (i) it uses every
height and every snapshot, (ii) Q is linear in the data, while x_c needs a noise threshold
(eps of docs/model.md eq. (4.1)) that makes it discontinuous in C_liq, and (iii) x_c(t) at the chosen
heights then stays an independent check of the calibrated model (compare.py).

The continuum model is solved once, with C_liq = 1: for a time-independent gdot the
equation dQ/dt = C_liq lap(gdot Q) is linear in C_liq t, so Q(t; C) = Q(C t; 1) and one
solution on a fine grid of scaled times s = C t gives the prediction for every C
(linear interpolation in s; workflow.analysis.continuum_setup).  The fit is the estimators'
one engine (workflow.analysis.estimators.fitting); its uncertainty is the larger of (a) the Gauss-Newton
standard error sqrt(s^2 / J^T J) (J = dr/dC, s^2 = residual variance) and (b) the standard
deviation of the estimates over a bootstrap of the snapshots, which also accounts for the
spatial correlation of the CG noise inside one snapshot.
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from continuum.profiles import W_MIN
from workflow.analysis import estimators as est
from workflow.analysis.compare import SURFACE_MARGIN
from workflow.analysis.continuum_setup import build_setup
from workflow.analysis.estimators import NAMES as ESTIMATOR_NAMES
from workflow.analysis.estimators import drain
from workflow.analysis.estimators.fitting import BOUND_FACTOR, at_top, upper_bound_retry
from workflow.analysis.estimators.model import build_context
from workflow.analysis.estimators.result import C_RANGE_DEFAULT, PAPER_OVER_ERF, Unavailable
from workflow.records import CalibrationRecord, FitResult
from workflow.analysis.time_window import restrict
from workflow.analysis.windows import until
from workflow.errors import UserError


def calibrate(dem, *, nx: int = 120, nz: int = 48, W_min: float = W_MIN, convention: str = "paper",
              initial: str = "dem", profile: str = "auto", c_lo: float = C_RANGE_DEFAULT[0], c_hi: float = C_RANGE_DEFAULT[1], n_s: int = 320,
              n_boot: int = 200, margin: float = SURFACE_MARGIN, smooth: bool = True,
              estimators=ESTIMATOR_NAMES, required=(), run_dir=None,
              t_range=None, until_s=None, law: str = "paper", law_params=None, fit_params=()) -> CalibrationRecord:
    """Calibrate C_liq of ``dem`` (workflow.analysis.inputs.DemData); returns the calibration
    record (``.to_json()``: the calibration.json content).

    C_liq is the ``field`` estimator (workflow.analysis.estimators.field: the kernel-consistent
    fit of the whole field; ``smooth=False``: the continuum regridded, unsmoothed), always in the
    paper's convention of (2.2) whatever ``convention`` the continuum was solved in (only
    C_liq gdot enters, so C_paper = C k/k_paper; C_liq_erf = sqrt(2) C_liq); the other
    ``estimators`` (drain, xc, micro) are evaluated beside it; one in ``required`` that cannot
    run (micro without burst dumps) is an error, the others are listed as unavailable.
    ``t_range`` (T0, T1): fit only the snapshots of shear times [T0, T1] s, the continuum starting
    from the DEM field at T0 (workflow.analysis.time_window; micro is unaffected).
    ``until_s`` T: fit the CG windows of the first T s of shear (each window's last snapshot <= T,
    workflow.analysis.windows), the calibration that forecasts the run; the whole run's field fit
    goes beside it (``C_liq_whole_run``).
    ``law``, ``law_params``: the transport law (continuum.laws) and its parameters besides C_liq,
    held fixed while C_liq is fitted (its measured data, e.g. n(z), taken from ``run_dir``);
    ``fit_params``: the law's parameters fitted with C_liq, each by the profile of the field
    misfit (workflow.analysis.law_fit); one the windows do not determine is refused by name."""
    if not (0 < c_lo < c_hi):
        raise UserError(f"C_liq bounds must satisfy 0 < lo < hi, got {c_lo}, {c_hi}")
    t0 = time.perf_counter()
    if run_dir is None and dem.paths.get("run_json"):
        run_dir = Path(dem.paths["run_json"]).parent.parent
    whole = None
    if until_s is not None:
        if t_range is not None:
            raise UserError("give either --t-range or --calibrate-until, not both")
        _, _, t1 = until(Path(run_dir), dem, float(until_s), Path(run_dir).name)
        whole = calibrate(dem, nx=nx, nz=nz, W_min=W_min, convention=convention, initial=initial, profile=profile,
                          c_lo=c_lo, c_hi=c_hi, n_s=n_s, n_boot=n_boot, margin=margin, smooth=smooth,
                          estimators=("field",), run_dir=run_dir, law=law, law_params=law_params,
                          fit_params=fit_params)
        t_range = (0.0, t1)
    smooth_initial = "level"
    if t_range is not None:
        dem = restrict(dem, *t_range)
        if dem.raw["t_window_start_s"] > 0:
            smooth_initial = "dem"              # a drained start: the continuum starts from the DEM field
    from continuum.grid import centres as cell_centres
    from workflow.analysis.law_data import law_data

    data = law_data(law, run_dir, dem, cell_centres(nz, dem.H))
    law_params = dict(law_params or {})
    law_fit = None
    if fit_params:
        from workflow.analysis.law_fit import profile_parameter, refuse_undetermined, summary

        if len(fit_params) > 1:
            raise UserError(f"law {law}: fit one parameter besides C_liq at a time (asked: {', '.join(fit_params)})")
        name = fit_params[0]
        prof = profile_parameter(dem, run_dir, law=law, name=name, fixed=law_params, law_data=data,
                                 setup_kw=dict(nx=nx, nz=nz, W_min=W_min, convention=convention, initial=initial,
                                               profile=profile),
                                 ctx_kw=dict(smooth=smooth, c_lo=c_lo, c_hi=c_hi, n_s=n_s, n_boot=n_boot,
                                             margin=margin, smooth_initial=smooth_initial), n_boot=n_boot)
        what = (f"the windows of shear {t_range[0]:g}-{t_range[1]:g} s" if t_range is not None else "the run's windows")
        refuse_undetermined(law, name, prof, what)
        law_params[name] = prof["v"]
        law_fit = {name: summary(prof)}
    setup = build_setup(dem, nx=nx, nz=nz, W_min=W_min, convention=convention, initial=initial,
                        profile=profile, law=law, law_params=law_params, law_data=data)
    names = ["field"] + [n for n in estimators if n != "field"]
    def field_at(hi):
        ctx = build_context(dem, run_dir, setup, smooth=smooth, c_lo=c_lo, c_hi=hi, n_s=n_s, n_boot=n_boot,
                            margin=margin, smooth_initial=smooth_initial)
        return ctx, est.run(ctx, ["field"])[0]["field"]

    (ctx, field), hi = upper_bound_retry(field_at, c_hi, lambda o, hi: at_top(o[1].extras["fit"]["C"],
                                                                                o[1].extras["fit"]["at_bound"], hi))
    f = field.extras["fit"]
    done, missing = est.run(ctx, names[1:], required=required)
    done = {"field": field, **done}
    k = ctx.to_paper
    fit = FitResult(**{**f, **{key: f[key] * k for key in ("C", "C_err", "C_err_jacobian", "C_err_bootstrap")}})
    # migration into the band (or none) is a result: the model's drift only drains the band, so a
    # field fit pinned at the lower bound then has no C_liq to give (docs/workflow.md, "Calibration")
    try:
        centre = drain.region(ctx)
        mig = drain.direction(drain.curve(dem.Q, centre, dem.Q0))
        mig.update(drain.compaction(dem.phi, dem.Q, centre))
        if "solid_fraction_change" in mig:
            mig["note"] += (f"; solid fraction {mig['solid_fraction_first']:.3f} -> {mig['solid_fraction_last']:.3f}, "
                            f"saturation Q/phi {mig['saturation_change_rel']:+.1%} ({mig['saturation_direction']})")
    except Unavailable as exc:
        mig = {"direction": "none", "note": str(exc)}
    low = f["at_bound"] and f["C"] <= c_lo * BOUND_FACTOR
    resolved = mig["direction"] == "outward" and not low and fit.C > 0
    why = {"inward": "migrates into the band", "none": "does not measurably leave the band"}.get(mig["direction"])
    note = ("" if resolved else
            f"C_liq unresolved: the DEM's liquid {why} ({mig.get('note', '')}), which the model's drift (it only "
            "drains the band) cannot describe" if why else
            f"C_liq unresolved: the field fit stops at its lower bound {c_lo:g}")
    sc = dem.scales
    what = ("continuum coarse-grained with the CG kernel and averaged over each CG window's dumps"
            if ctx.smooth else "continuum regridded on the CG points (no smoothing)")
    smoothing = {"applied": ctx.smooth, "requested": smooth, "note": ctx.smoothing_note,
                 "kernel_width": ctx.kernel.width if ctx.kernel else None,
                 "kernel_cut": ctx.kernel.cut if ctx.kernel else None,
                 "wall": ctx.kernel.wall if ctx.kernel else None, "window_times": ctx.subtimes_note,
                 "units": "d_p"}
    return CalibrationRecord(
        C_liq=fit.C, C_liq_err=fit.C_err, C_liq_err_jacobian=fit.C_err_jacobian,
        C_liq_err_bootstrap=fit.C_err_bootstrap,
        C_liq_m2=sc.c_liq_to_si(fit.C), C_liq_err_m2=sc.c_liq_to_si(fit.C_err),
        units="C_liq non-dimensional (C_liq/d_p^2); *_m2 in m^2",
        objective="least squares of Q/Q0, continuum vs DEM, every CG point with "
                  f"{margin} <= z <= H-{margin} (d_p), every snapshot after shear start; " + what,
        fit=fit, bounds=[c_lo, hi], setup=replace(setup.record(), convention="paper"), margin=margin,
        t=dem.t.tolist(), Q0=dem.Q0, V=dem.V, W_top=dem.W_top, H_fit=dem.H_fit, alpha=dem.alpha, **dem.fit_err,
        band_fit_ok=dem.band_fit_ok, band_fit_note=dem.band_fit_note, profile=setup.profile,
        W_rows=setup.W_rows.tolist(), z_rows=setup.z.tolist(), scales=sc.as_attrs(),
        forward_solve_wall_s=ctx.solve_wall_s.get("W*1", float("nan")), forward_solve_info=ctx.solve_info,
        wall_s=time.perf_counter() - t0, inputs=dem.paths,
        convention="paper", fit_convention=convention, C_liq_erf=field.C_liq_erf,
        C_liq_err_erf=field.C_liq_err * PAPER_OVER_ERF,
        smoothing=smoothing, estimators={n: r.to_json() for n, r in done.items()},
        estimators_unavailable=missing, t_range=list(t_range) if t_range is not None else None,
        until_s=float(until_s) if until_s is not None else None,
        C_liq_whole_run=whole.C_liq if whole else None, C_liq_whole_run_err=whole.C_liq_err if whole else None,
        migration=mig, C_liq_resolved=bool(resolved), C_liq_note=note, law_fit=law_fit)
