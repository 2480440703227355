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
(linear interpolation in s).  The uncertainty is the larger of (a) the Gauss-Newton
standard error sqrt(s^2 / J^T J) (J = dr/dC, s^2 = residual variance) and (b) the standard
deviation of the estimates over a bootstrap of the snapshots, which also accounts for the
spatial correlation of the CG noise inside one snapshot.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from continuum.grid import bulk_rows, centres, regrid
from continuum.profiles import W_MIN
from workflow.analysis.cell_problem import CellProblem
from workflow.analysis.compare import SURFACE_MARGIN
from workflow.analysis.records import CalibrationRecord, FitResult, SetupRecord
from workflow.analysis.estimators.result import C_RANGE_DEFAULT
from workflow.analysis.estimators import NAMES as ESTIMATOR_NAMES
from workflow.analysis.estimators.fitting import (BOOTSTRAP_SPAN, BOUND_FACTOR, BRENT_XATOL, SCAN_POINTS, at_bound,
                                                  at_top, upper_bound_retry)
from workflow.errors import UserError


# ---------------------------------------------------------------------------------------
# the continuum set-up derived from a DEM run
@dataclass
class ContinuumSetup(CellProblem):
    """Non-dimensional continuum problem on the half cell matching one DEM run."""

    x: np.ndarray          # (nx,) cell centres in [0, Lx]
    z: np.ndarray          # (nz,) cell centres in [0, H]
    gdot: np.ndarray       # (nz, nx) shear rate (docs/model.md eq. (2.2) with W(z) of (2.1))
    Q_init: np.ndarray     # (nz, nx) initial liquid content
    initial: str
    profile: str = "fit21"
    W_rows: np.ndarray | None = None

    def W_at(self, z) -> np.ndarray:
        """Band width at heights z (linear in the rows)."""
        return np.interp(np.asarray(z, float), self.z, self.W_rows)

    @property
    def nx(self) -> int:
        return self.x.size

    @property
    def nz(self) -> int:
        return self.z.size

    def record(self) -> SetupRecord:
        """The settings that rebuild this set-up from the same DEM run (calibration.json "setup")."""
        return SetupRecord(nx=self.nx, nz=self.nz, Lx=self.Lx, H=self.H, V=self.V, Q0=self.Q0,
                           W_top=self.W_top, H_fit=self.H_fit, alpha=self.alpha, W_min=self.W_min,
                           convention=self.convention, initial=self.initial, profile=self.profile)


def band_rows(dem, z, W_min: float, profile: str = "auto") -> tuple[np.ndarray, str]:
    """W on the rows z: (2.1) with the fitted parameters ("fit21"), the erf fits W(z) of the CG
    interpolated ("measured"), or "auto" (fit21 when the (2.1) fit is sane, else measured)."""
    from continuum.profiles import band_width

    if profile not in ("auto", "fit21", "measured"):
        raise UserError(f"profile must be auto, fit21 or measured, got {profile!r}")
    if profile == "auto":
        profile = "fit21" if dem.band_fit_ok else "measured"
    if profile == "fit21":
        W = np.asarray(band_width(np.asarray(z) - dem.z0, W_top=dem.W_top, H=dem.H_fit, alpha=dem.alpha,
                                  W_min=W_min), float)
    else:
        if dem.W_z.size < 2:
            raise UserError("profile 'measured' needs the W(z) list of fit.json")
        W = np.maximum(np.interp(z, dem.W_zz, dem.W_z), W_min)
    return W, profile


def build_setup(dem, *, nx: int = 120, nz: int = 48, W_min: float = W_MIN, convention: str = "erf",
                initial: str = "dem", profile: str = "auto") -> ContinuumSetup:
    """Continuum problem for ``dem`` (a workflow.analysis.inputs.DemData).

    gdot(x, z): (2.2) with W(z) of the fitted (2.1) (W_top, H_fit, alpha), floored at W_min
    (default continuum.profiles.W_MIN, docs/model.md eq. (2.1)).
    convention "erf" (default) is the derivative of the erf profile the CG fit uses for v_y,
    so gdot is the DEM's own shear rate; "paper" is the paper's prefactor (docs/model.md eq. (2.2)).
    initial "dem": Q_init is the DEM initial state regridded (its wall and surface structure
    is then carried by both models alike); "uniform": Q0 everywhere (the paper's choice).
    """
    from continuum.profiles import shear_rate

    if nx < 4 or nz < 2:
        raise UserError(f"continuum grid {nx} x {nz} too small (need nx >= 4, nz >= 2)")
    if initial not in ("dem", "uniform"):
        raise UserError(f"initial must be 'dem' or 'uniform', got {initial!r}")
    x = centres(nx, dem.Lx)
    z = centres(nz, dem.H)
    W, profile = band_rows(dem, z, W_min, profile)
    gdot = np.asarray(shear_rate(x[None, :], W[:, None], V=dem.V, convention=convention), float)
    if initial == "dem":
        Q_init = regrid(dem.Q[0], dem.x, dem.z, x, z)
    else:
        Q_init = np.full((nz, nx), dem.Q0)
    return ContinuumSetup(x=x, z=z, gdot=gdot, Q_init=Q_init, Q0=dem.Q0, V=dem.V, Lx=dem.Lx, H=dem.H,
                          W_top=dem.W_top, H_fit=dem.H_fit, alpha=dem.alpha, W_min=W_min,
                          convention=convention, initial=initial, profile=profile, W_rows=W)


def solve_setup(setup: ContinuumSetup, times, *, C_liq: float = 1.0, scheme: str = "fast", dt=None,
                rtol: float = 1e-3):
    """The full model (3.1) of ``setup`` at ``times`` -> continuum.solvers.ContinuumResult
    (fast scheme at relative tolerance ``rtol``: tighter than the package default, since the
    calibration differentiates the solution with respect to C_liq)."""
    from continuum.solvers import solve_full

    return solve_full(times=np.asarray(times, float), C_liq=C_liq, Q0=setup.Q0, nx=setup.nx, nz=setup.nz,
                      Lx=setup.Lx, H=setup.H, gdot=setup.gdot, scheme=scheme, dt=dt, V=setup.V,
                      W_top=setup.W_top, alpha=setup.alpha, W_min=setup.W_min,
                      convention=setup.convention, Q_init=setup.Q_init, **({"rtol": rtol} if scheme == "fast" else {}))


# ---------------------------------------------------------------------------------------
# Q(t; C) = Q(C t; 1)
@dataclass
class ScaledSolution:
    """Solution at C_liq = 1 on scaled times s (ascending, s[0] = 0); fields (ns, ...)."""

    s: np.ndarray
    F: np.ndarray

    def at(self, s_query) -> np.ndarray:
        """Fields at scaled times s_query (linear in s); raises beyond the solved range."""
        s_query = np.atleast_1d(np.asarray(s_query, float))
        if s_query.max() > self.s[-1] * (1 + 1e-12):
            raise ValueError(f"scaled time {s_query.max():g} beyond the solved range {self.s[-1]:g}")
        j = np.clip(np.searchsorted(self.s, s_query) - 1, 0, self.s.size - 2)
        w = (s_query - self.s[j]) / (self.s[j + 1] - self.s[j])
        w = w.reshape((-1,) + (1,) * (self.F.ndim - 1))
        return (1 - w) * self.F[j] + w * self.F[j + 1]


#: the unit solution's time grid reaches these factors below the smallest and above the largest C t
TIME_GRID_MARGINS = (0.999, 1.001)


def scaled_time_grid(t_data, c_lo: float, c_hi: float, n: int = 320) -> np.ndarray:
    """s = 0 plus n geometric points covering C t for C in [c_lo, c_hi] and every data time."""
    tpos = np.asarray(t_data, float)
    tpos = tpos[tpos > 0]
    return np.concatenate([[0.0], np.geomspace(c_lo * tpos.min() * TIME_GRID_MARGINS[0],
                                              c_hi * tpos.max() * TIME_GRID_MARGINS[1], n)])


# ---------------------------------------------------------------------------------------
def sse_per_snapshot(model: ScaledSolution, t, data, C) -> np.ndarray:
    """(nC, nt) sums of squared residuals; model.F is (ns, m) observations, data (nt, m)."""
    C = np.atleast_1d(np.asarray(C, float))
    out = np.empty((C.size, len(t)))
    for i, c in enumerate(C):                       # nC small (a few hundred); inner work vectorised
        r = model.at(c * np.asarray(t)) - data
        out[i] = np.einsum("ij,ij->i", r, r)
    return out


#: the field fit's bootstrap grid (estimators.fitting.BOOTSTRAP_POINTS for the other estimators: the
#: two engines differ here, and unifying them changes the field's error; issue 18)
FIELD_BOOTSTRAP_POINTS = 481


def fit_c_liq(model: ScaledSolution, t, data, *, c_lo: float, c_hi: float, n_boot: int = 200,
              seed: int = 0) -> FitResult:
    """Least-squares C_liq of ``data`` (nt, m) at times ``t`` (> 0) given the unit solution ``model``."""
    from scipy.optimize import minimize_scalar

    t = np.asarray(t, float)
    if t.size < 1 or np.any(t <= 0):
        raise UserError("calibration needs snapshots after the start of shearing (t > 0)")
    grid = np.geomspace(c_lo, c_hi, SCAN_POINTS)
    sse = sse_per_snapshot(model, t, data, grid).sum(axis=1)
    k = int(np.argmin(sse))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    res = minimize_scalar(lambda lc: sse_per_snapshot(model, t, data, math.exp(lc)).sum(),
                          bounds=(math.log(a), math.log(b)), method="bounded",
                          options={"xatol": BRENT_XATOL})
    C = float(math.exp(res.x))
    bound = at_bound(C, c_lo, c_hi)

    # (a) Gauss-Newton standard error from the Jacobian dr/dC
    r0 = (model.at(C * t) - data).ravel()
    h = 1e-4 * C
    J = ((model.at((C + h) * t) - model.at((C - h) * t)) / (2 * h)).ravel()
    n = r0.size
    s2 = float(r0 @ r0) / max(n - 1, 1)
    jj = float(J @ J)
    err_j = math.sqrt(s2 / jj) if jj > 0 else float("inf")

    # (b) bootstrap over snapshots on a fine local grid, parabola-refined
    err_b = float("nan")
    if t.size >= 3 and n_boot > 0:
        fine = C * np.geomspace(1 / BOOTSTRAP_SPAN, BOOTSTRAP_SPAN, FIELD_BOOTSTRAP_POINTS)
        fine = fine[(fine >= c_lo) & (fine <= c_hi)]
        S = sse_per_snapshot(model, t, data, fine)                   # (nf, nt)
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, t.size, size=(n_boot, t.size))
        w = np.zeros((n_boot, t.size))
        np.add.at(w, (np.repeat(np.arange(n_boot), t.size), idx.ravel()), 1.0)
        obj = w @ S.T                                                # (B, nf)
        kb = np.clip(np.argmin(obj, axis=1), 1, fine.size - 2)
        lf = np.log(fine)
        y0, y1, y2 = (obj[np.arange(n_boot), kb + d] for d in (-1, 0, 1))
        den = y0 - 2 * y1 + y2
        shift = np.where(den > 0, 0.5 * (y0 - y2) / np.where(den > 0, den, 1), 0.0)
        est = np.exp(lf[kb] + np.clip(shift, -1, 1) * (lf[1] - lf[0]))
        err_b = float(np.std(est, ddof=1))
    err = max(err_j, err_b) if math.isfinite(err_b) else err_j
    return FitResult(C=C, C_err=err, C_err_jacobian=err_j, C_err_bootstrap=err_b, rss=float(r0 @ r0),
                     n_points=n, n_snapshots=int(t.size), rms_residual=math.sqrt(float(r0 @ r0) / n),
                     at_bound=bound, bootstrap_samples=n_boot if math.isfinite(err_b) else 0)


# ---------------------------------------------------------------------------------------
def observation_mask(dem, margin: float = SURFACE_MARGIN) -> np.ndarray:
    """Rows of the DEM grid used in the fit: ``margin`` (d_p) away from the plate and the surface."""
    rows = bulk_rows(dem.z, dem.H, margin)
    if rows.sum() < 2:
        rows = np.ones_like(dem.z, bool)
    return rows


def fit_unit_solver(dem, setup: ContinuumSetup, unit_solve, *, c_lo: float, c_hi: float, n_s: int = 320,
                    n_boot: int = 200, margin: float = SURFACE_MARGIN):
    """Fit C of dQ/dt = C M Q given ``unit_solve(s) -> (Q (ns, nz, nx) at C = 1, info)`` on the
    grid of ``setup``.  Returns (FitResult, forward wall s, info, upper bound used)."""
    rows = observation_mask(dem, margin)
    t_data = dem.t[1:]
    data = (dem.Q[1:][:, rows, :] / dem.Q0).reshape(t_data.size, -1)
    def fit_at(hi):
        s = scaled_time_grid(t_data, c_lo, hi, n_s)
        tf = time.perf_counter()
        Q, info = unit_solve(s)
        forward_wall = time.perf_counter() - tf
        obs = regrid(Q, setup.x, setup.z, dem.x, dem.z[rows]) / dem.Q0
        model = ScaledSolution(s=s, F=obs.reshape(s.size, -1))
        return fit_c_liq(model, t_data, data, c_lo=c_lo, c_hi=hi, n_boot=n_boot), forward_wall, info

    (fit, forward_wall, info), hi = upper_bound_retry(fit_at, c_hi, lambda o, hi: at_top(o[0].C, o[0].at_bound, hi))
    return fit, forward_wall, info, hi


def calibrate(dem, *, nx: int = 120, nz: int = 48, W_min: float = W_MIN, convention: str = "paper",
              initial: str = "dem", profile: str = "auto", c_lo: float = C_RANGE_DEFAULT[0], c_hi: float = C_RANGE_DEFAULT[1], n_s: int = 320,
              n_boot: int = 200, margin: float = SURFACE_MARGIN, smooth: bool = True,
              estimators=ESTIMATOR_NAMES, required=(), run_dir=None,
              t_range=None, until_s=None) -> CalibrationRecord:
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
    goes beside it (``C_liq_whole_run``)."""
    from dataclasses import replace as _replace

    from workflow.analysis import estimators as est
    from workflow.analysis.estimators.model import build_context
    from workflow.analysis.estimators.result import PAPER_OVER_ERF

    if not (0 < c_lo < c_hi):
        raise UserError(f"C_liq bounds must satisfy 0 < lo < hi, got {c_lo}, {c_hi}")
    t0 = time.perf_counter()
    if run_dir is None and dem.paths.get("run_json"):
        from pathlib import Path
        run_dir = Path(dem.paths["run_json"]).parent.parent
    whole = None
    if until_s is not None:
        from pathlib import Path

        from workflow.analysis.windows import until
        if t_range is not None:
            raise UserError("give either --t-range or --calibrate-until, not both")
        _, _, t1 = until(Path(run_dir), dem, float(until_s), Path(run_dir).name)
        whole = calibrate(dem, nx=nx, nz=nz, W_min=W_min, convention=convention, initial=initial, profile=profile,
                          c_lo=c_lo, c_hi=c_hi, n_s=n_s, n_boot=n_boot, margin=margin, smooth=smooth,
                          estimators=("field",), run_dir=run_dir)
        t_range = (0.0, t1)
    smooth_initial = "level"
    if t_range is not None:
        from workflow.analysis.time_window import restrict
        dem = restrict(dem, *t_range)
        if dem.raw["t_window_start_s"] > 0:
            smooth_initial = "dem"              # a drained start: the continuum starts from the DEM field
    setup = build_setup(dem, nx=nx, nz=nz, W_min=W_min, convention=convention, initial=initial,
                        profile=profile)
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
    from workflow.analysis.estimators import drain as _drain
    from workflow.analysis.estimators.result import Unavailable
    try:
        centre = _drain.region(ctx)
        mig = _drain.direction(_drain.curve(dem.Q, centre, dem.Q0))
        mig.update(_drain.compaction(dem.phi, dem.Q, centre))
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
        fit=fit, bounds=[c_lo, hi], setup=_replace(setup.record(), convention="paper"), margin=margin,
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
        migration=mig, C_liq_resolved=bool(resolved), C_liq_note=note)
