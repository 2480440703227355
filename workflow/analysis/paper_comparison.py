# SPDX-License-Identifier: GPL-2.0-or-later
"""A paper-width DEM run against the paper's own numbers (Roy et al. 2021; docs/model.md §5, §6).

What is compared (metrics.json ``paper_comparison``, docs/workflow.md):
- W(z): the run's (2.1) fit beside the paper's (W_top = 4, H = 8, alpha = 0.88);
- x_c(t) at z = 3.6 and 5.4 d_p, t* in [0, 72], three ways: the DEM (the thresholded
  centroid (4.1) of Q interpolated to the height, threshold Q0_z (1 + eps_z) of the first CG
  window, as in workflow.analysis.compare); the full continuum model (3.1) with the paper's own
  parameters (C* = 3.099 in the paper's gdot convention sqrt(2/pi) V/W, its (2.1) fit, uniform
  Q0, its 400 x 100 grid; x_c(72) = 8.86 and 10.50 at its grid rows z = 3.56 and 5.40, docs/model.md §5);
  and the full model with this run's calibration (its W(z), its initial state, its C*);
- Q(x) at the last time at both heights, and the peak locus x_c(z) at the last time;
- the paper's reported DEM behaviour, each as a number with a criterion (``criteria``);
- the cost: the DEM wall time against the paper's 6-7 days, the continuum solves against its
  30 min.

Time: t* here is on the paper's scale gdot_c^s = sqrt(2/pi) (V / W_top) exp(-3/2) with the
paper's W_top = 8.9 mm (0.360 1/s for V = 0.018 m/s, docs/model.md §6), so t* = 72 is 200 s of shear
for every run and the three curves are compared at the same physical instants (the run's own
report uses the scale of its own W_top).  Lengths in d_p.  C* = C_liq / d_p^2 does not depend
on the time scale; C_paper = C_erf / sqrt(2) (the two gdot prefactors of docs/model.md eq. (2.2) differ by
sqrt(2) and only C gdot enters (3.1)).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from coarse_grain.smoothing import profile_smoothing
from continuum.grid import bulk_rows
from continuum import profiles as pr
from workflow.analysis.compare import SURFACE_MARGIN, WALL_MARGIN, features, mean_relative_error, row_baseline
from workflow.records import CalibrationRecord, CompletionRecord
from workflow.records.heights import paper_key
from workflow.analysis.units import Scales

# ---- the paper's numbers (docs/model.md §1, §2, §5, §6) ----------------------------------
WIDTH_DP = 60                    # cell width L / d_p
W_TOP_SI = 8.9e-3                # m: the W_top behind gdot_c^s = 0.360 1/s (docs/model.md §6)
PAPER_FIT = {"W_top": pr.W_TOP, "H": pr.H_FILL, "alpha": pr.ALPHA}
PAPER_C = pr.C_LIQ               # 3.099, paper convention
PAPER_HEIGHTS = tuple(f * pr.H_FILL for f in pr.COMPARISON_HEIGHT_FRACTIONS)   # d_p: 3.6, 5.4 (docs/model.md §5)
PAPER_T_MAX = 72.0
PAPER_XC72 = {"z=3.6": 8.86, "z=5.4": 10.50}   # docs/model.md §5, full model at its grid rows 3.56 / 5.40
PAPER_W = {"z=3.6": 3.0, "z=5.4": 3.5}         # docs/model.md eq. (2.1): "W(3.6) ~ 3, W(5.4) ~ 3.5"
PAPER_GRID = (400, 100)          # nx over L/2 = 30, nz over H = 8 (docs/model.md §2, paper numerics)
PAPER_DEM_S = (6 * 86400.0, 7 * 86400.0)
PAPER_CONTINUUM_S = 30 * 60.0
PAPER_DT = 1e-4                  # the paper's time step (theta scheme)

# ---- the criteria (stated, so that each verdict is a number against a threshold) ---------
W_TOL = 0.10          # W(z) agrees with the paper's when within 10 % (a 10 % error in W moves an
                      # x_c-fitted C by 2.5-3.6x, docs/model.md §5)
XC_TOL = 0.10         # x_c(t) curves agree when their mean relative difference is <= 10 %
LINEAR_TOL = 0.10     # locus "nearly linear": largest deviation from a straight line <= 10 % of its range
LAST_WINDOWS = 3      # the spread over the last windows is the noise yardstick of a DEM peak number


def paper_scales(d_p: float, V: float) -> Scales:
    """The paper's unit scales for a run of diameter d_p (m) and shear velocity V (m/s)."""
    return Scales(d_p=d_p, V=V, W_top=W_TOP_SI)


def applies(L_m: float, d_p_m: float) -> bool:
    """Whether a run is paper-width (L = 60 d_p, to 1 %): the report then shows the section."""
    return abs(L_m / d_p_m - WIDTH_DP) <= 0.01 * WIDTH_DP


def calibrated_c(cal: CalibrationRecord) -> dict:
    """C* of a calibration in both conventions: {"paper", "erf", "convention"} (the convention
    the calibration fitted in: the record's ``convention``, else its continuum set-up's)."""
    conv = cal.convention or cal.setup.convention
    C = float(cal.C_liq)
    if conv == "paper":
        return {"paper": C, "erf": C * math.sqrt(2.0), "convention": conv}
    return {"paper": C / math.sqrt(2.0), "erf": C, "convention": conv}


# ---- profile numbers -------------------------------------------------------------------
def peak_width(x, Q, q0, eps=0.0) -> np.ndarray:
    """RMS width sigma = sqrt(int (x - x_c)^2 Qt dx / int Qt dx) of the excess Qt (4.1) over the
    last axis; NaN where there is no excess."""
    x = np.asarray(x, float)
    Qt = np.clip(np.asarray(Q, float) - (1 + eps) * q0, 0.0, None)
    den = Qt.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        xc = (Qt * x).sum(axis=-1) / den
        var = (Qt * (x - xc[..., None]) ** 2).sum(axis=-1) / den
    return np.where(den > 0, np.sqrt(var), np.nan)


def peak_height(Q, q0) -> np.ndarray:
    """Largest excess (max_x Q - q0) / q0 over the last axis."""
    return (np.max(np.asarray(Q, float), axis=-1) - q0) / q0


def linearity(z, xc) -> dict:
    """How straight a locus x_c(z) is: largest deviation from the least-squares line as a fraction
    of the locus' range (``nonlinearity``), and d2x_c/dz2 of a least-squares parabola
    (``curvature``, 1/d_p; > 0: x_c(z) convex)."""
    z, xc = np.asarray(z, float), np.asarray(xc, float)
    ok = np.isfinite(z) & np.isfinite(xc)
    if ok.sum() < 4:
        return {"nonlinearity": None, "curvature": None, "slope": None, "n": int(ok.sum())}
    z, xc = z[ok], xc[ok]
    line = np.polyfit(z, xc, 1)
    dev = np.max(np.abs(xc - np.polyval(line, z)))
    span = float(xc.max() - xc.min())
    par = np.polyfit(z, xc, 2)
    return {"nonlinearity": float(dev / span) if span > 0 else None, "curvature": float(2 * par[0]),
            "slope": float(line[0]), "n": int(z.size), "z_range": [float(z.min()), float(z.max())]}


def far_field_change(x, Q, Q_init, x_c: float, sigma: float, Lx: float) -> tuple[float, float]:
    """(x_far, mean Q / mean Q_init - 1) over the far field x_c + 3 sigma <= x <= Lx - WALL_MARGIN
    (beyond the peak, clear of the side wall's glued layer and kernel reach); NaN if it is empty."""
    x = np.asarray(x, float)
    lo = x_c + 3 * sigma
    far = (x >= lo) & (x <= Lx - WALL_MARGIN) if math.isfinite(lo) else np.zeros(x.size, bool)
    if far.sum() < 2:
        return lo, float("nan")
    return lo, float(np.mean(np.asarray(Q)[far]) / np.mean(np.asarray(Q_init)[far]) - 1)


def _f(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _ratio(a, b):
    a, b = _f(a), _f(b)
    return None if a is None or b is None or b == 0 else a / b


# ---- the comparison --------------------------------------------------------------------
@dataclass
class PaperComparison:
    """metrics: the JSON-ready ``paper_comparison`` of metrics.json; curves: arrays for figures."""

    metrics: dict
    curves: dict = field(default_factory=dict)


def solve_paper_model(times) -> tuple:
    """The full model (3.1) with the paper's parameters on its grid at ``times`` (paper t*):
    -> (continuum.solvers.ContinuumResult, wall s)."""
    import warnings

    from continuum.solvers import ContinuumWarning, solve_full

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ContinuumWarning)
        res = solve_full(times=times, nx=PAPER_GRID[0], nz=PAPER_GRID[1], scheme="fast")
    return res, time.perf_counter() - t0


def paper_scheme_rate(n_steps: int = 200) -> dict:
    """Wall time of ``n_steps`` steps of the paper's own scheme (theta, dt = 1e-4, 400 x 100,
    dimension-split tridiagonal sweeps) and its projection to t* = 72 (720,000 steps)."""
    import warnings

    from continuum.solvers import ContinuumWarning, solve_full

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ContinuumWarning)
        solve_full(times=[n_steps * PAPER_DT], nx=PAPER_GRID[0], nz=PAPER_GRID[1], scheme="paper", dt=PAPER_DT)
    wall = time.perf_counter() - t0
    total = PAPER_T_MAX / PAPER_DT
    return {"steps_timed": n_steps, "wall_s": wall, "steps_to_t72": int(round(total)),
            "projected_wall_s": wall / n_steps * total}


def compare_with_paper(dem, cal, complete: CompletionRecord | None = None, *, heights=PAPER_HEIGHTS,
                       t_max: float = PAPER_T_MAX, time_paper_scheme: bool = True) -> PaperComparison:
    """Everything of the module docstring for ``dem`` (workflow.analysis.inputs.DemData) with its
    calibration ``cal`` (workflow.records.CalibrationRecord) and DEM summary ``complete``
    (its dem/complete.json record, or None)."""
    from continuum.grid import nearest, regrid
    from workflow.analysis.continuum_setup import solve_setup
    from workflow.analysis.continuum_runs import calibrated_setup

    sc = dem.scales
    ps = paper_scales(sc.d_p, sc.V)
    to_paper = ps.shear_rate_1_s                       # paper t* per second
    t_s = np.asarray(dem.t_si, float) - float(dem.raw["t_shear_s"])
    t_s[0] = max(t_s[0], 0.0)
    tp = t_s * to_paper                                 # paper t* of every CG window
    spacing = float(np.median(np.diff(tp))) if tp.size > 1 else 0.0
    use = np.nonzero(tp <= t_max + 0.5 * spacing)[0]
    use = use if use.size >= 2 else np.arange(min(2, tp.size))
    tp, last = tp[use], int(use[-1])
    hs = [float(h) for h in heights]
    keys = [paper_key(h) for h in hs]

    # -- DEM at the heights: Q interpolated between CG rows, baseline of the first window
    Qh = regrid(dem.Q[use], dem.x, dem.z, dem.x, np.asarray(hs))        # (nt, nh, nx), linear in z
    base = [row_baseline(dem.x, Qh[0, i], dem.Lx) for i in range(len(hs))]
    xc_dem = np.stack([features(dem.x, Qh[:, i], *base[i])[0] for i in range(len(hs))])

    # -- the paper's model: uniform Q0, its parameters, its grid rows nearest the heights
    times_p = np.unique(np.concatenate([tp[tp > 0], [t_max], np.linspace(0.0, max(t_max, tp[-1]), 73)[1:]]))
    res_p, wall_p = solve_paper_model(times_p)
    rows_p = [nearest(res_p.z, h) for h in hs]
    xc_p_all = np.stack([np.asarray(features(res_p.x, res_p.Q[:, r], pr.Q0_PAPER, 0.0)[0]) for r in rows_p])
    xc_p = np.full((len(hs), tp.size), np.nan)
    for j, t in enumerate(tp):
        if t > 0:
            xc_p[:, j] = xc_p_all[:, nearest(times_p, t)]
    i72 = nearest(times_p, t_max)            # the paper's check: x_c(72)
    il = nearest(times_p, tp[-1])           # the run's last window

    # -- the calibrated model: the run's own set-up and C*, at the same windows (its t = 0 is the
    #    first CG window, as in the calibration)
    setup = calibrated_setup(dem, cal)
    t0 = time.perf_counter()
    res_c = solve_setup(setup, dem.t[use], C_liq=cal.C_liq)
    wall_c = time.perf_counter() - t0
    Qc = regrid(np.asarray(res_c.Q), setup.x, setup.z, dem.x, np.asarray(hs))       # (nt, nh, nx)
    xc_cal = np.stack([features(dem.x, Qc[:, i], *base[i])[0] for i in range(len(hs))])

    # -- W(z): the run's (2.1) fit and the paper's at the heights
    W_run = [float(pr.band_width(h - dem.z0, dem.W_top, dem.H_fit, dem.alpha, 0.0)) for h in hs]
    W_pap = [float(pr.band_width(h, **PAPER_FIT, W_min=0.0)) for h in hs]
    W_meas = [float(np.interp(h, dem.W_zz, dem.W_z)) if dem.W_z.size else float("nan") for h in hs]

    # -- peak numbers at the last window (and their spread over the last windows)
    tail = slice(max(0, tp.size - LAST_WINDOWS), tp.size)
    Qp_last = np.stack([res_p.Q[il, r] for r in rows_p])                 # (nh, nxp)
    Kp, Kd = profile_smoothing(res_p.x, hi=pr.HALF_WIDTH), profile_smoothing(dem.x, hi=dem.Lx)
    per_h, prof = {}, {}
    for i, (h, k) in enumerate(zip(hs, keys)):
        q0, eps = base[i]
        wd = peak_width(dem.x, Qh[tail, i], q0, eps)
        hd = peak_height(Qh[tail, i], q0)
        Qp_s, Qc_s = Qp_last[i] @ Kp.T, Qc[-1, i] @ Kd.T        # the models seen through the CG kernel
        wp = float(peak_width(res_p.x, Qp_s, pr.Q0_PAPER))
        hp = float(peak_height(Qp_s, pr.Q0_PAPER))
        wc = float(peak_width(dem.x, Qc_s, q0, eps))
        hc = float(peak_height(Qc_s, q0))
        raw = {"width_paper_model_raw": _f(peak_width(res_p.x, Qp_last[i], pr.Q0_PAPER)),
               "height_paper_model_raw": _f(peak_height(Qp_last[i], pr.Q0_PAPER)),
               "width_calibrated_raw": _f(peak_width(dem.x, Qc[-1, i], q0, eps)),
               "height_calibrated_raw": _f(peak_height(Qc[-1, i], q0))}
        xd_last = float(xc_dem[i, -1])
        far_d, far_change = far_field_change(dem.x, Qh[-1, i], Qh[0, i], xd_last, float(wd[-1]), dem.Lx)
        far_p, far_change_p = far_field_change(res_p.x, Qp_last[i], np.full(res_p.x.size, pr.Q0_PAPER),
                                               float(xc_p_all[i, il]), wp, float(res_p.x[-1]))
        per_h[k] = {
            "z": h, "z_paper_model_row": float(res_p.z[rows_p[i]]), "Q0_z": q0, "eps_z": eps,
            "W_run_fit": W_run[i], "W_run_measured": W_meas[i], "W_paper_fit": W_pap[i], "W_paper_text": PAPER_W[k]
            if k in PAPER_W else None,
            "x_c_tmax_dem": _f(xd_last), "x_c_tmax_paper_model": _f(xc_p_all[i, il]),
            "x_c72_paper_reported": PAPER_XC72.get(k), "x_c_tmax_calibrated": _f(xc_cal[i, -1]),
            "x_c_mean_rel_diff_dem_vs_paper_model": mean_relative_error(xc_dem[i, 1:], xc_p[i, 1:]),
            "x_c_mean_rel_diff_dem_vs_calibrated": mean_relative_error(xc_dem[i, 1:], xc_cal[i, 1:]),
            "width_dem": _f(wd[-1]), "width_dem_spread": _f(np.nanstd(wd)) if np.isfinite(wd).sum() > 1 else None,
            "width_paper_model": _f(wp), "width_calibrated": _f(wc),
            "height_dem": _f(hd[-1]), "height_dem_spread": _f(np.nanstd(hd)) if np.isfinite(hd).sum() > 1 else None,
            "height_paper_model": _f(hp), "height_calibrated": _f(hc),
            "far_field_from_x_dem": _f(far_d), "far_field_change_dem": _f(far_change),
            "far_field_from_x_paper_model": _f(far_p), "far_field_change_paper_model": _f(far_change_p),
            **raw,
        }
        prof[k] = {"x_dem": dem.x, "Q_dem": Qh[-1, i] / q0, "Q_dem_0": Qh[0, i] / q0,
                   "x_paper": res_p.x, "Q_paper": Qp_last[i] / pr.Q0_PAPER, "Q_cal": Qc[-1, i] / q0,
                   "Q_paper_smoothed": Qp_s / pr.Q0_PAPER, "Q_cal_smoothed": Qc_s / q0}

    # -- peak locus at the last window, bulk rows
    bulk = bulk_rows(dem.z, dem.H, SURFACE_MARGIN)
    zl = dem.z[bulk]
    Qc_rows = regrid(np.asarray(res_c.Q)[-1], setup.x, setup.z, dem.x, zl)
    loc_d, loc_c = [], []
    for j, r in enumerate(np.nonzero(bulk)[0]):
        q0, eps = row_baseline(dem.x, dem.Q[0, r], dem.Lx)
        loc_d.append(float(features(dem.x, dem.Q[last, r], q0, eps)[0]))
        loc_c.append(float(features(dem.x, Qc_rows[j], q0, eps)[0]))
    pb = bulk_rows(res_p.z, pr.H_FILL, SURFACE_MARGIN)
    loc_p = np.asarray(features(res_p.x, res_p.Q[il][pb], pr.Q0_PAPER, 0.0)[0], float)
    lin = {"dem": linearity(zl, loc_d), "paper_model": linearity(res_p.z[pb], loc_p),
           "calibrated": linearity(zl, loc_c)}

    # -- cost
    cost = {"paper_dem_s": list(PAPER_DEM_S), "paper_continuum_s": PAPER_CONTINUUM_S,
            "paper_model_solve_s": wall_p, "paper_model_solver": f"fast (adaptive TR-BDF2), "
            f"{PAPER_GRID[0]} x {PAPER_GRID[1]}, t* up to {float(times_p[-1]):.4g}",
            "calibrated_model_solve_s": wall_c,
            "calibrated_model_grid": [int(setup.nx), int(setup.nz)]}
    if complete:
        w = complete.wall_time_s
        cost.update({"dem_wall_s": w, "dem_ranks": complete.ranks, "dem_steps": complete.steps,
                     "dem_atoms": complete.atoms,
                     "dem_particle_steps_per_s": complete.particle_steps_per_s,
                     "dem_speedup_vs_paper": [PAPER_DEM_S[0] / w, PAPER_DEM_S[1] / w] if w else None})
    cost["paper_model_speedup_vs_paper"] = PAPER_CONTINUUM_S / wall_p
    if time_paper_scheme:
        cost["paper_scheme"] = paper_scheme_rate()

    C = calibrated_c(cal)
    fit = {"run": {"W_top": dem.W_top, "H": dem.H_fit, "alpha": dem.alpha, **dem.fit_err},
           "paper": dict(PAPER_FIT)}
    metrics = {
        "t_max": float(tp[-1]), "t_max_run_scale": float(dem.t[last]), "t_max_s": float(t_s[last]),
        "time_scale": {"shear_rate_1_s": to_paper, "W_top_m": W_TOP_SI,
                       "note": "t* = t gdot_c^s with the paper's W_top (docs/model.md §6), t in s since the "
                               "shear start"},
        "width_dp": float(round(2 * dem.Lx, 3)),
        "W_top": dem.W_top, "H": dem.H_fit, "alpha": dem.alpha, "fit": fit,
        "C": {"calibrated_paper": C["paper"], "calibrated_erf": C["erf"], "calibration_convention": C["convention"],
              "calibrated_err_paper": cal.C_liq_err * C["paper"] / cal.C_liq,
              "paper": PAPER_C, "paper_over_calibrated": PAPER_C / C["paper"]},
        "heights": hs,
        "x_c_dem": {k: [[float(t), _f(x)] for t, x in zip(tp, xc_dem[i])] for i, k in enumerate(keys)},
        "x_c_paper_model": {k: [[float(t), _f(x)] for t, x in zip(tp, xc_p[i])] for i, k in enumerate(keys)},
        "x_c_calibrated": {k: [[float(t), _f(x)] for t, x in zip(tp, xc_cal[i])] for i, k in enumerate(keys)},
        "paper_model_check": {k: {"x_c72": _f(xc_p_all[i, i72]), "paper": PAPER_XC72.get(k),
                                  "z_row": float(res_p.z[rows_p[i]])} for i, k in enumerate(keys)},
        "per_height": per_h,
        "peak_locus": {"z": zl.tolist(), "x_c_dem": [_f(v) for v in loc_d], "x_c_calibrated": [_f(v) for v in loc_c],
                       "z_paper_model": res_p.z[pb].tolist(), "x_c_paper_model": [_f(v) for v in loc_p],
                       "linearity": lin},
        "cost": cost,
    }
    metrics["criteria"] = criteria(metrics)
    curves = {"t": tp, "xc_dem": xc_dem, "xc_paper": xc_p, "xc_cal": xc_cal, "keys": keys, "profiles": prof,
              "t_paper_fine": times_p, "xc_paper_fine": xc_p_all,
              "W": {"z": dem.W_zz, "W": dem.W_z, "z0": dem.z0, "H": dem.H}}
    return PaperComparison(metrics=metrics, curves=curves)


def _verdict(value, ok: bool | None, rule: str, **extra) -> dict:
    return {"value": value, "holds": ok, "rule": rule, **extra}


def criteria(m: dict) -> dict:
    """The paper's reported DEM behaviour (docs/model.md §5) and the run's W fit, each a measured number
    against a stated threshold; ``holds`` is None where the number could not be measured."""
    out = {}
    ph = m["per_height"]
    for k, p in ph.items():
        r = _ratio(p["W_run_fit"], p["W_paper_fit"])
        out[f"W_matches_paper_{k}"] = _verdict(r, None if r is None else abs(r - 1) <= W_TOL,
                                               f"W_run(z) / W_paper(z) within 1 +- {W_TOL:g}")
        d = p["x_c_mean_rel_diff_dem_vs_paper_model"]
        out[f"x_c_agrees_with_paper_model_{k}"] = _verdict(
            d, None if d is None or not math.isfinite(d) else d <= XC_TOL,
            f"mean |x_c^DEM - x_c^paper model| / x_c^paper model over 0 < t* <= t_max <= {XC_TOL:g}")
        d = p["x_c_mean_rel_diff_dem_vs_calibrated"]
        out[f"x_c_agrees_with_calibrated_{k}"] = _verdict(
            d, None if d is None or not math.isfinite(d) else d <= XC_TOL,
            f"mean |x_c^DEM - x_c^calibrated| / x_c^calibrated over 0 < t* <= t_max <= {XC_TOL:g}")
        for model in ("paper_model", "calibrated"):
            r = _ratio(p["width_dem"], p[f"width_{model}"])
            s = _ratio(p["width_dem_spread"], p[f"width_{model}"])
            out[f"dem_peak_wider_than_{model}_{k}"] = _verdict(
                r, None if r is None else r - 1 > 2 * (s or 0.0),
                "sigma_DEM / sigma_model - 1 > 2 x the spread of sigma_DEM over the last "
                f"{LAST_WINDOWS} windows (sigma: RMS width of Q - Q0_z(1+eps_z) > 0; the model seen through "
                "the CG kernel, std 1 d_p along x)", spread=s, raw_ratio=_ratio(p["width_dem"], p[f"width_{model}_raw"]))
            r = _ratio(p["height_dem"], p[f"height_{model}"])
            s = _ratio(p["height_dem_spread"], p[f"height_{model}"])
            out[f"dem_peak_lower_than_{model}_{k}"] = _verdict(
                r, None if r is None else 1 - r > 2 * (s or 0.0),
                "1 - h_DEM / h_model > 2 x the spread of h_DEM over the last windows "
                "(h: largest (Q - Q0)/Q0; the model through the CG kernel)", spread=s,
                raw_ratio=_ratio(p["height_dem"], p[f"height_{model}_raw"]))
        c, e = p["far_field_change_dem"], p["eps_z"]
        out[f"far_field_unchanged_{k}"] = _verdict(
            c, None if c is None else abs(c) <= e,
            "|mean Q(t_max) / mean Q(0) - 1| over x_c + 3 sigma <= x <= L/2 - 3 (DEM) <= eps_z, the row's "
            "initial relative noise (the (4.1) threshold margin)", eps_z=e,
            paper_model=p["far_field_change_paper_model"])
    lin = m["peak_locus"]["linearity"]
    nd, npm = lin["dem"]["nonlinearity"], lin["paper_model"]["nonlinearity"]
    out["dem_locus_nearly_linear"] = _verdict(nd, None if nd is None else nd <= LINEAR_TOL,
                                              f"largest deviation of x_c^DEM(z) from its line <= {LINEAR_TOL:g} x "
                                              "its range (bulk rows, last window)",
                                              paper_model=npm, calibrated=lin["calibrated"]["nonlinearity"])
    out["dem_locus_straighter_than_paper_model"] = _verdict(
        None if nd is None or npm is None else nd / npm if npm else None,
        None if nd is None or npm is None else nd < npm, "nonlinearity(DEM) < nonlinearity(paper model)")
    return out
