"""Beyond the paper: the two causes it names for its DEM-continuum gap, as options.

1. C_liq(depth): C(z) = C_1 n(z), n(z) = N_c(z) / <N_c> the wet-contact number (liquid bridges
   per particle, each bridge counted at both particles' heights) measured from the DEM bridge
   dumps after the start of shearing, normalised to mean 1 over the bulk rows.
   Model: dQ/dt = div( C(z) grad(gdot Q) ) (MODEL.md 3.1 with a depth-dependent coefficient).
2. Gravity flux: dQ/dt = C lap(gdot Q) + d(u_g Q)/dz, a downward drift of the liquid with
   speed u_g = kappa C (first-order upwind, no flux through the plate and the surface).

Both are built on the continuum package's conservative operators (column sums zero) and
integrated with its adaptive TR-BDF2 scheme; each is calibrated exactly like the baseline
(Q(t; C) = Q(C t; 1) for a fixed shape n(z) or ratio kappa), the gravity variant over a small
grid of kappa.  Errors: RMS over every snapshot and bulk point of (Q_cont - Q_DEM)/Q0 (the
calibration objective) and the max over the comparison heights of the x_c error.
"""
from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from workflow import layout
from workflow.analysis.calibrate import fit_unit_solver, regrid
from workflow.analysis.compare import compare_fields
from workflow.errors import UserError

KAPPAS = (0.0, 0.001, 0.005, 0.025, 0.125)


def variants_file(run: Path) -> Path:
    return layout.continuum_dir(run) / "variants.json"


# ---------------------------------------------------------------------------------------
def _grad(n: int, h: float) -> sp.csr_matrix:
    """(n-1, n) differences across the interior faces / h."""
    return sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n), format="csr") / h


def depth_operator(gdot: np.ndarray, c_rows: np.ndarray, dz: float, dx: float) -> sp.csr_matrix:
    """div(c(z) grad(gdot Q)) on (nz, nx) cells, no flux; c_rows (nz,) at the cell centres,
    arithmetic means on the z faces.  Column sums are zero (conservative)."""
    nz, nx = gdot.shape
    Gx, Gz = _grad(nx, dx), _grad(nz, dz)
    Lx = sp.kron(sp.diags(c_rows), -(Gx.T @ Gx), format="csr")
    cf = 0.5 * (c_rows[1:] + c_rows[:-1])
    Lz = sp.kron(-(Gz.T @ sp.diags(cf) @ Gz), sp.identity(nx), format="csr")
    return ((Lx + Lz) @ sp.diags(gdot.ravel())).tocsr()


def gravity_operator(nz: int, nx: int, dz: float, u: float) -> sp.csr_matrix:
    """d(u Q)/dz for a downward speed u >= 0: upwind flux -u Q_upper through each interior
    z face, nothing through the plate or the surface.  Column sums are zero."""
    diag = np.full(nz, -u / dz)
    diag[0] = 0.0                                  # the bottom cell keeps what it receives
    Mz = sp.diags([diag, np.full(nz - 1, u / dz)], [0, 1], format="csr")
    return sp.kron(Mz, sp.identity(nx), format="csr")


def _integrate(M, q0, s):
    from continuum.schemes import trbdf2_integrate

    Q, it = trbdf2_integrate(M, q0.ravel(), s, rtol=1e-4)
    return np.asarray(Q).reshape((len(s),) + q0.shape), {"steps": it.steps}


# ---------------------------------------------------------------------------------------
def contact_numbers(run: Path, z_edges_m: np.ndarray, max_snapshots: int = 8) -> np.ndarray:
    """Mean wet-contact number per particle in each z bin (SI edges), over up to
    ``max_snapshots`` sheared snapshots of the DEM dumps; NaN where a bin holds no particle."""
    from coarse_grain.dump_reader import expand_glob, iter_snapshots
    from workflow.analysis.inputs import read_json, run_value

    rj = read_json(layout.run_json(run), "DEM run description")
    cols = rj.get("bridges_columns")
    if not cols:
        raise UserError(f"{layout.run_json(run)}: no bridges_columns (a dry run has no liquid bridges)")
    k_zi, k_zj, k_vb = cols.index("zi"), cols.index("zj"), cols.index("bridge_volume")
    t_shear = run_value(rj, "t_shear", layout.run_json(run), default=0.0)
    dt = run_value(rj, "dt", layout.run_json(run))
    a_files = expand_glob(layout.atoms_glob(run), "atoms dump")
    b_files = expand_glob(layout.bridges_glob(run), "bridges dump")
    nb = z_edges_m.size - 1
    n_part, n_bond = np.zeros(nb), np.zeros(nb)
    steps_a = {}
    for snap in iter_snapshots(a_files):
        if snap.step * dt > t_shear:
            steps_a[snap.step] = snap
    chosen = sorted(steps_a)[-max_snapshots:]
    if not chosen:
        raise UserError(f"{layout.dumps_dir(run)}: no atoms snapshot after the start of shearing")
    for snap in iter_snapshots(b_files):
        if snap.step not in chosen:
            continue
        a = steps_a[snap.step]
        free = a.column("type") == 1
        n_part += np.histogram(a.column("z")[free], bins=z_edges_m)[0]
        d = snap.data
        if d.size:
            wet = d[:, k_vb] > 0
            n_bond += np.histogram(d[wet, k_zi], bins=z_edges_m)[0] + np.histogram(d[wet, k_zj], bins=z_edges_m)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n_part > 0, n_bond / n_part, np.nan)


def depth_profile(run: Path, dem, z_cells: np.ndarray) -> dict:
    """n(z) on the continuum rows: the measured contact number, normalised to mean 1 in the bulk."""
    edges_nd = np.linspace(0.0, dem.H, max(4, int(round(dem.H))) + 1)
    nc = contact_numbers(run, edges_nd * dem.scales.d_p)
    centres = 0.5 * (edges_nd[1:] + edges_nd[:-1])
    ok = np.isfinite(nc) & (nc > 0)
    if ok.sum() < 2:
        raise UserError(f"{layout.dumps_dir(run)}: too few wet contacts to measure N_c(z)")
    n = np.interp(z_cells, centres[ok], nc[ok])
    return {"z_bins": centres.tolist(), "N_c": nc.tolist(), "n_rows": (n / n.mean()).tolist()}


# ---------------------------------------------------------------------------------------
def _score(dem, setup, Q_dem_times):
    Qc = regrid(Q_dem_times, setup.x, setup.z, dem.x, dem.z)
    cmp = compare_fields(dem.x, dem.z, dem.t, dem.Q, Qc, dem.Lx, H=dem.H)
    rows = (dem.z >= 1.0) & (dem.z <= dem.H - 1.0)
    rms = float(np.sqrt(np.mean(((Qc - dem.Q)[1:, rows]) ** 2)) / dem.Q0)
    xe = [v for v in cmp["x_c_rel_error"].values() if np.isfinite(v)]
    return rms, (max(xe) if xe else float("nan")), cmp["x_c_rel_error"]


def run_variants(run: Path, *, n_boot: int = 50) -> dict:
    """Calibrate and score the baseline and the two variants; returns variants.json content."""
    from workflow.analysis.inputs import load
    from workflow.analysis.continuum_runs import calibrated_setup, load_calibration

    dem = load(run)
    cal = load_calibration(run)
    setup = calibrated_setup(dem, cal)
    dz, dx = setup.H / setup.nz, setup.Lx / setup.nx
    lo, hi = float(cal["C_liq"]) / 10, float(cal["C_liq"]) * 10     # around the baseline calibration
    out = {}

    def fit_and_score(name, M_unit, extra):
        t0 = time.perf_counter()
        fit, fwall, _, _ = fit_unit_solver(dem, setup, lambda s: _integrate(M_unit, setup.Q_init, s),
                                           c_lo=lo, c_hi=hi, n_s=160, n_boot=n_boot)
        Qt, _ = _integrate(fit.C * M_unit, setup.Q_init, dem.t)
        rms, xe, per = _score(dem, setup, Qt)
        return {"C_liq": fit.C, "C_liq_err": fit.C_err, "field_l2_error": rms, "x_c_rel_error_max": xe,
                "x_c_rel_error": per, "wall_s": time.perf_counter() - t0, "extra": extra}

    ones = np.ones(setup.nz)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out["baseline"] = fit_and_score("baseline", depth_operator(setup.gdot, ones, dz, dx), "C constant")
        note = []
        try:
            t0 = time.perf_counter()
            prof = depth_profile(run, dem, setup.z)
            tp = time.perf_counter() - t0
            v = fit_and_score("depth", depth_operator(setup.gdot, np.asarray(prof["n_rows"]), dz, dx),
                              "n(z) from N_c")
            v["wall_s"] += tp
            v["contact_numbers"] = prof
            out["C_liq(depth)"] = v
        except (UserError, ValueError, FileNotFoundError) as exc:
            note.append(f"C_liq(depth) not measured: {exc}")
        best = None
        t0 = time.perf_counter()
        A = depth_operator(setup.gdot, ones, dz, dx)
        kappas = list(KAPPAS[1:])
        tried = []
        while kappas:
            kappa = kappas.pop(0)
            v = fit_and_score("gravity", A + gravity_operator(setup.nz, setup.nx, dz, kappa), f"kappa={kappa:g}")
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
    write_json(variants_file(run), json_safe(v))
    return variants_file(run)
