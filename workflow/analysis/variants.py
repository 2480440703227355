# SPDX-License-Identifier: GPL-2.0-or-later
"""Beyond the paper: the two causes it names for its DEM-continuum gap, as options.

1. C_liq(depth): C(z) = C_1 n(z), n(z) = N_c(z) / <N_c> the wet-contact number (liquid bridges
   per particle, each bridge counted at both particles' heights) that the cg stage measured in
   the DEM dumps after the start of shearing (workflow.analysis.contacts, cg/fields.h5),
   normalised to mean 1 over the continuum rows.
   Model: dQ/dt = div( C(z) grad(gdot Q) ) (docs/model.md eq. (3.1) with a depth-dependent coefficient).
2. Gravity flux: dQ/dt = C lap(gdot Q) + d(u_g Q)/dz, a downward drift of the liquid with
   speed u_g = kappa C (first-order upwind, no flux through the plate and the surface).

Both are transport laws of continuum.laws ("depth" and "gravity"; the baseline is "depth" with
n = 1, the paper's law), conservative (column sums zero) and integrated with the adaptive TR-BDF2
scheme; each is calibrated exactly like the baseline (the laws declare Q(t; C) = Q(C t; 1) for a
fixed shape n(z) or ratio kappa), the gravity variant over a small grid of kappa.  Errors: RMS over every snapshot and bulk point of (Q_cont - Q_DEM)/Q0 (the
calibration objective) and the max over the comparison heights of the x_c error.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from continuum import laws
from continuum.grid import bulk_rows, regrid
from continuum.operators import integrate
from workflow import layout
from workflow.analysis.compare import SURFACE_MARGIN, compare_fields
from workflow.analysis.continuum_setup import ContinuumSetup, ScaledSolution, observation_mask, scaled_time_grid
from workflow.analysis.estimators.fitting import at_top, fit_scalar, upper_bound_retry
from workflow.analysis.law_data import depth_profile
from workflow.errors import UserError

KAPPAS = (0.0, 0.001, 0.005, 0.025, 0.125)


def unit_matrix(setup: ContinuumSetup, law: str, data: dict | None = None, **shape):
    """The operator M of ``law`` at C = 1 on ``setup``'s cells: dQ/dt = C M Q (the law must
    declare that its solution scales with C, TransportLaw.scales_with_C)."""
    lw = laws.get(law)
    if not lw.scales_with_C:
        raise UserError(f"law {law}: its solution does not scale with C; the variants' fit needs one that does")
    p = lw.with_C(lw.params(**shape), 1.0)
    return lw.matrix_2d(p, setup.gdot, setup.H / setup.nz, setup.Lx / setup.nx, data)


# ---------------------------------------------------------------------------------------
#: the bootstrap grid of the variants' fits (estimators.fitting.BOOTSTRAP_POINTS for the estimators):
#: the variants were measured with this finer grid, kept so that their results stay the same
UNIT_BOOTSTRAP_POINTS = 481


def fit_unit_solver(dem, setup: ContinuumSetup, unit_solve, *, c_lo: float, c_hi: float, n_s: int = 320,
                    n_boot: int = 200, margin: float = SURFACE_MARGIN):
    """Fit C of dQ/dt = C M Q given ``unit_solve(s) -> (Q (ns, nz, nx) at C = 1, info)`` on the
    grid of ``setup``.  Returns (FitResult, forward wall s, info, upper bound used)."""
    rows = observation_mask(dem, margin)
    t_data = dem.t[1:]
    if t_data.size < 1 or np.any(t_data <= 0):
        raise UserError("calibration needs snapshots after the start of shearing (t > 0)")
    data = (dem.Q[1:][:, rows, :] / dem.Q0).reshape(t_data.size, -1)
    def fit_at(hi):
        s = scaled_time_grid(t_data, c_lo, hi, n_s)
        tf = time.perf_counter()
        Q, info = unit_solve(s)
        forward_wall = time.perf_counter() - tf
        obs = regrid(Q, setup.x, setup.z, dem.x, dem.z[rows]) / dem.Q0
        model = ScaledSolution(s=s, F=obs.reshape(s.size, -1))
        fit = fit_scalar(lambda C: model.at(C * t_data) - data, c_lo=c_lo, c_hi=hi, n_boot=n_boot,
                         boot_points=UNIT_BOOTSTRAP_POINTS)
        return fit, forward_wall, info

    (fit, forward_wall, info), hi = upper_bound_retry(fit_at, c_hi, lambda o, hi: at_top(o[0].C, o[0].at_bound, hi))
    return fit, forward_wall, info, hi


# ---------------------------------------------------------------------------------------
def _score(dem, setup, Q_dem_times):
    Qc = regrid(Q_dem_times, setup.x, setup.z, dem.x, dem.z)
    cmp = compare_fields(dem.x, dem.z, dem.t, dem.Q, Qc, dem.Lx, H=dem.H)
    rows = bulk_rows(dem.z, dem.H, SURFACE_MARGIN)
    rms = float(np.sqrt(np.mean(((Qc - dem.Q)[1:, rows]) ** 2)) / dem.Q0)
    xe = [v for v in cmp["x_c_rel_error"].values() if np.isfinite(v)]
    return rms, (max(xe) if xe else float("nan")), cmp["x_c_rel_error"]


def run_variants(run: Path, *, n_boot: int = 50) -> dict:
    """Calibrate and score the baseline and the two variants; returns variants.json content.

    A variant's record holds "warnings" (the TR-BDF2 integrator's, continuum.schemes) when its
    fit or its final solution raised any."""
    from workflow.analysis.continuum_runs import calibrated_setup, load_calibration
    from workflow.analysis.inputs import load

    dem = load(run)
    cal = load_calibration(run)
    setup = calibrated_setup(dem, cal, run)
    lo, hi = cal.C_liq / 10, cal.C_liq * 10     # around the baseline calibration
    out = {}

    def fit_and_score(M_unit, extra):
        t0 = time.perf_counter()
        fit, _, info, _ = fit_unit_solver(dem, setup, lambda s: integrate(M_unit, setup.Q_init, s),
                                          c_lo=lo, c_hi=hi, n_s=160, n_boot=n_boot)
        Qt, info_t = integrate(fit.C * M_unit, setup.Q_init, dem.t)
        rms, xe, per = _score(dem, setup, Qt)
        v = {"C_liq": fit.C, "C_liq_err": fit.C_err, "field_l2_error": rms, "x_c_rel_error_max": xe,
             "x_c_rel_error": per, "wall_s": time.perf_counter() - t0, "extra": extra}
        if info["warnings"] or info_t["warnings"]:
            v["warnings"] = info["warnings"] + info_t["warnings"]
        return v

    ones = np.ones(setup.nz)
    out["baseline"] = fit_and_score(unit_matrix(setup, "depth", {"n_rows": ones}), "C constant")
    note = []
    t0 = time.perf_counter()
    try:
        prof = depth_profile(run, dem, setup.z)
    except UserError as exc:
        note.append(f"C_liq(depth) not measured: {exc}")
    else:
        tp = time.perf_counter() - t0
        v = fit_and_score(unit_matrix(setup, "depth", {"n_rows": np.asarray(prof["n_rows"])}), "n(z) from N_c")
        v["wall_s"] += tp
        v["contact_numbers"] = prof
        out["C_liq(depth)"] = v
    best = None
    t0 = time.perf_counter()
    kappas = list(KAPPAS[1:])
    tried = []
    while kappas:
        kappa = kappas.pop(0)
        v = fit_and_score(unit_matrix(setup, "gravity", kappa=kappa), f"kappa={kappa:g}")
        tried.append(kappa)
        if best is None or v["field_l2_error"] < best["field_l2_error"]:
            best = v
            if not kappas and len(tried) < len(KAPPAS) + 2:   # best at the top: go on, x5, twice at most
                kappas.append(kappa * 5)
    best["wall_s"] = time.perf_counter() - t0
    best["extra"] += f" (best of kappa = u_g/C in {tried})"
    out["gravity flux"] = best
    base = out["baseline"]["field_l2_error"]
    verdict = []
    for name, v in out.items():
        if name == "baseline":
            continue
        gain = (base - v["field_l2_error"]) / base if base > 0 else 0.0
        v["relative_error_reduction"] = gain
        change = f"lowers it by {100 * gain:.1f} %" if gain > 0 else f"raises it by {-100 * gain:.1f} %"
        verdict.append(f"{name} ({v['extra']}): {'wins' if gain > 0.01 else 'does not win'}; vs the baseline's "
                       f"RMS DEM-continuum error {base:.3g} it {change}, at {v['wall_s']:.2g} s "
                       f"(baseline {out['baseline']['wall_s']:.2g} s)")
    return {"variants": out, "note": "; ".join(verdict + note) + ". Default off: the report's main "
            "comparison uses the baseline.", "default": "baseline"}


def write_variants(run: Path) -> Path:
    from workflow.atomic import json_safe, write_json

    v = run_variants(run)
    write_json(layout.variants_file(run), json_safe(v))
    return layout.variants_file(run)
