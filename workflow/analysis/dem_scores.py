# SPDX-License-Identifier: GPL-2.0-or-later
"""Scores of one DEM run for the DEM's speed-accuracy trade (docs/scenes.md, "The DEM's
speed-accuracy trade"; the grouping and decisions are in workflow.analysis.dem_settings).

A run is scored on what its earlier pipeline stages wrote (no DEM is run here):
- the (2.1) fit of cg/fit.json: W_top, H, alpha (d_p) with their fit errors;
- the calibrated C_liq* of calibrate/calibration.json (every estimator it holds, with its
  shear-rate convention);
- the band-centre row means from cg/fields.h5: the mean Q/Q0 over |x| < W(z)/sqrt(2), W(z) of
  the (2.1) fit (floored at 1.5 d_p, docs/model.md §2), at the comparison heights 0.45 H and 0.675 H
  and averaged row by row over the bulk 1 d_p <= z <= H_bed - 1 d_p (each row weighted equally),
  against t* (docs/model.md §2 units);
- from the bridge dumps of the shear stage: the mean volume of a wet bridge (d_p^3) and the
  wet-contact number per free particle (wet bridge ends on free particles / free particles);
- dem/complete.json: the total liquid drift and the cost (wall s, particle-steps, rate, ranks,
  machine load).

The band-centre row mean is not the drain estimator's D(t) (workflow/analysis/estimators/drain.py
``centre_mask`` / ``curve``: one mean over every point of the region, so a wider row weighs more,
and W(z) of the calibration's set-up): at one height the two are the same number, over the bulk
they differ (0.4 % on a tiny run, more than the digits docs/sensitivity.md quotes), so this
one keeps its definition and is named for it in the code: the band-centre *row mean*
(band_centre_liquid, band_centre_row_scores).  Its records keep the keys ``drain`` (the curves),
``drain_late`` and ``drain_late_z*``, which the shipped measurements (validation/dem_settings,
validation/sensitivity), the DEM trade and the design sweeps' closure (workflow/closure/data.py)
read: "drain_late" in a record is this row mean, never the late D(t) of the drain estimator
(docs/scenes.md, "The DEM's speed-accuracy trade").
"""
from __future__ import annotations

import glob
import math
from pathlib import Path

import numpy as np

from continuum.grid import bulk_rows, nearest
from coarse_grain.bridges import BridgeColumns
from coarse_grain.dump_reader import DumpFormatError, iter_file
from continuum import profiles as pr
from workflow import layout
from workflow.analysis.inputs import band_fit_sane, measured_band, surface_width
from workflow.records import CalibrationRecord, CompletionRecord, FitRecord, RunRecord
from workflow.records.heights import score_key
from workflow.dem.deck import FREE_TYPE
from workflow.errors import UserError

W_FLOOR_DP = pr.W_MIN       # docs/model.md §2: W >= 1.5 d_p
COMPARISON_FRACTIONS = pr.COMPARISON_HEIGHT_FRACTIONS   # the paper's z = 3.6 and 5.4 of H = 8 (docs/model.md §5)
LATE_FRACTION = 0.75        # "late" = CG windows centred in the last quarter of the shear
BULK_MARGIN_DP = 1.0        # bulk rows: 1 d_p from the plate and from the surface


# --- pure measurements -------------------------------------------------------------------------
def band_centre_liquid(Q: np.ndarray, x: np.ndarray, z: np.ndarray, W: np.ndarray, Q0: float,
                       rows: np.ndarray) -> np.ndarray:
    """The band-centre row mean: mean Q/Q0 over the band centre |x| < W(z)/sqrt(2) of each CG row
    of ``rows`` (bool or index array into z), then over the rows, per time window: Q (nt, nz, nx),
    x (nx), z (nz), W (nz), same length unit; returns (nt,).  Rows are weighted equally (each row
    is a mean over its own band): not the drain estimator's point mean (module docstring)."""
    Q = np.asarray(Q, float)
    inside = np.abs(np.asarray(x, float))[None, :] < (np.asarray(W, float) / math.sqrt(2.0))[:, None]
    sel = np.zeros(len(z), bool)
    sel[rows] = True
    inside &= sel[:, None]
    n = inside.sum(axis=1)
    keep = n > 0
    if not keep.any():
        raise ValueError("no CG cell inside the band centre on the chosen rows")
    row_mean = (Q * inside[None]).sum(axis=2)[:, keep] / n[keep][None, :]
    return row_mean.mean(axis=1) / Q0



def bridge_counts(free_ids: np.ndarray, id_i: np.ndarray, id_j: np.ndarray, vb: np.ndarray
                  ) -> tuple[float, int, int]:
    """(sum of wet bridge volumes, number of wet bridges, wet bridge ends on free particles) of
    one snapshot; wet = V_b > 0; ``free_ids`` the ids of the free particles."""
    vb = np.asarray(vb, float)
    wet = vb > 0
    ends = np.isin(id_i[wet], free_ids).sum() + np.isin(id_j[wet], free_ids).sum()
    return float(vb[wet].sum()), int(wet.sum()), int(ends)


# --- readers of one run ------------------------------------------------------------------------
def fit_scores(run: Path, d_p: float, H_bed: float | None = None) -> dict:
    """W_top, H, alpha of the (2.1) fit (d_p; alpha dimensionless) with their errors.  When the
    fit failed or does not describe the measured band (workflow.analysis.inputs.band_fit_sane,
    the test calibrate uses), they are NaN (left out of the seed spread) with the reason in
    band_fit_note, and ``W_z_dp`` / ``z_dp`` (the measured W(z), z from the floor) stand in for
    the drain region."""
    path = layout.fit_file(run)
    fit = FitRecord.from_json(path)
    ok = fit.ok
    out = {"band_fit_ok": ok, "band_fit_note": "" if ok else "the (2.1) fit did not converge (fit.json "
                                                               "band_fit_ok false)"}
    if ok:                             # a failed fit may hold nulls: no number to check
        for key, scale in (("W_top", d_p), ("H", d_p), ("alpha", 1.0)):
            out[key] = float(fit.require(key)) / scale
            out[key + "_err"] = float(fit.require(key + "_err")) / scale
    W_list, z_list = measured_band(fit)
    if ok and H_bed is not None:
        z0 = fit.origin
        out["band_fit_ok"], why = band_fit_sane(out["W_top"] * d_p, out["H"] * d_p, out["alpha"], H_bed - z0,
                                                W_list, z_list)
        out["band_fit_note"] = "" if out["band_fit_ok"] else why
    if not out["band_fit_ok"]:
        if W_list.size < 2:
            raise UserError(f"{path}: the (2.1) fit is unusable ({out['band_fit_note']}) and fewer than 2 "
                            "measured W(z) values")
        for key in ("W_top", "H", "alpha"):
            out[key] = out[key + "_err"] = math.nan
        out["W_z_dp"], out["z_dp"] = (W_list / d_p).tolist(), (z_list / d_p).tolist()
    return out


def calibration_scores(run: Path) -> dict:
    """C_liq* (and its error) of every estimator calibration.json holds: the top-level field fit
    as ``C_liq``, each entry NAME of "estimators" (workflow.analysis.estimators) as
    ``C_liq_NAME``; ``convention`` the shear-rate convention they are in."""
    cal = CalibrationRecord.from_json(layout.calibration_file(run))
    out = {"convention": cal.convention, "C_liq": float(cal.require("C_liq")),
           "C_liq_err": float(cal.require("C_liq_err"))}

    def number(v) -> float:            # an error the fit could not give is null: NaN, a score not given
        return float("nan") if v is None else float(v)
    for name, est in cal.estimators.items():
        if isinstance(est, dict) and "C_liq" in est:
            out[f"C_liq_{name}"] = number(est["C_liq"])
            out[f"C_liq_{name}_err"] = number(est.get("C_liq_err"))
    return out


def band_centre_row_scores(run: Path, rj: RunRecord, fit: dict) -> dict:
    """The band-centre row mean Q/Q0 (band_centre_liquid) against t* at the comparison heights and
    over the bulk (curves, key "drain"), and its late value (the mean of the CG windows in the last
    quarter of the shear, keys "drain_late", "drain_late_z*": the module docstring says why the
    keys keep that name)."""
    import h5py

    d_p, Q0, H_fill, H_bed = (float(v) for v in rj.require("d_p", "Q0", "H", "H_bed"))
    path = layout.cg_file(run)
    if not path.exists():
        raise UserError(f"{path}: missing (CG fields); run `wetshear cg RUN` first")
    try:
        with h5py.File(path, "r") as f:
            Q, x, z, t = (f[k][()] for k in ("Q", "x", "z", "t"))
            nsnap = f["scalars/n_snapshots"][()] if "scalars/n_snapshots" in f else np.ones(len(t))
    except (OSError, KeyError) as exc:
        raise UserError(f"{path}: cannot read Q, x, z, t ({exc})") from None
    if fit["band_fit_ok"]:
        W = pr.band_width(z / d_p, fit["W_top"], fit["H"], fit["alpha"], W_FLOOR_DP) * d_p   # (2.1)
    else:                  # the measured W(z), as calibrate's profile "auto" takes it then
        W = np.maximum(np.interp(z / d_p, fit["z_dp"], fit["W_z_dp"]), W_FLOOR_DP) * d_p
    fit_W_top = fit["W_top"] if fit["band_fit_ok"] else surface_width(np.asarray(fit["W_z_dp"]), np.asarray(fit["z_dp"]),
                                                                      H_bed / d_p)
    t_since = t - float(rj.require("shear_start_time"))
    gdot_c = pr.reference_shear_rate(float(rj.require("V")), fit_W_top * d_p)       # the time scale, docs/model.md §2
    curves = {}
    bulk = bulk_rows(z, H_bed, BULK_MARGIN_DP * d_p)
    rows = {score_key(frac * H_fill / d_p): [nearest(z, frac * H_fill)]
            for frac in COMPARISON_FRACTIONS}
    for key, sel in {**rows, "bulk": bulk}.items():
        try:
            curves[key] = band_centre_liquid(Q, x, z, W, Q0, sel)
        except ValueError as exc:   # band_centre_liquid's own check: no cell in the band centre
            raise UserError(f"{path}: drain {key}: {exc} (W_top = {fit_W_top:g} d_p)") from None
    shear_s = rj.shear_s if rj.shear_s is not None else float(t_since[-1])
    late = t_since >= LATE_FRACTION * shear_s
    if not late.any():
        late = t_since == t_since.max()
    w = np.asarray(nsnap, float)[late]
    out = {"t_star": (t_since * gdot_c).tolist(), "t_s": t_since.tolist(),
           "drain": {k: v.tolist() for k, v in curves.items()},
           "drain_late": float(np.average(curves["bulk"][late], weights=w)),
           "late_window_t_star": [float(t_since[late].min() * gdot_c), float(t_since[late].max() * gdot_c)]}
    for k, v in curves.items():
        if k != "bulk":
            out[f"drain_late_{k}"] = float(np.average(v[late], weights=w))
    return out


def _own_files(run: Path, pattern: str, what: str) -> list[str]:
    """The run's own regular files matching ``pattern`` (none: []); a link out of the run or a pipe
    is refused before any is read (coarse_grain.dump_reader.expand_glob)."""
    from coarse_grain.dump_reader import expand_glob

    try:
        return expand_glob(pattern, what, inside=str(run))
    except FileNotFoundError:
        return []
    except ValueError as exc:
        raise UserError(str(exc)) from None


def bridge_scores(run: Path, rj: RunRecord, stride: int = 1) -> dict:
    """Mean wet-bridge volume (d_p^3) and wet-contact number per free particle over the shear:
    every ``stride``-th dump after the shear start (atoms + bridges of the same timestep),
    averaged as totals (sum of volumes / sum of bridges, sum of ends / sum of free particles)."""
    d_p = float(rj.require("d_p"))
    start = int(rj.require("shear_start_step"))
    atoms = {int(Path(p).name.split(".")[1]): p for p in _own_files(run, layout.atoms_glob(run), "atoms dump")}
    bridges = {int(Path(p).name.split(".")[1]): p for p in _own_files(run, layout.bridges_glob(run), "bridges dump")}
    steps = sorted(s for s in atoms if s > start and s in bridges)[::max(1, int(stride))]
    if not steps:
        raise UserError(f"{layout.dumps_dir(run)}: no atoms + bridges dumps after the shear start "
                        f"(step {start})")
    cols = BridgeColumns()
    vol = nb = ends = nfree = 0.0
    for s in steps:
        try:
            a = next(iter_file(atoms[s]))
            b = next(iter_file(bridges[s]))
        except (StopIteration, DumpFormatError) as exc:
            raise UserError(f"{atoms[s]} / {bridges[s]}: unreadable snapshot ({exc})") from None
        ids = a.column("id")
        free = ids[a.column("type").astype(int) == FREE_TYPE]
        data = b.data
        v, n, e = bridge_counts(free, data[:, cols.idi - 1], data[:, cols.idj - 1], data[:, cols.vb - 1])
        vol, nb, ends, nfree = vol + v, nb + n, ends + e, nfree + len(free)
    return {"bridge_volume_dp3": vol / nb / d_p ** 3 if nb else float("nan"),
            "wet_contacts_per_particle": ends / nfree if nfree else float("nan"),
            "bridge_snapshots": len(steps)}


def setting_of(rj: RunRecord, complete: CompletionRecord, run: Path) -> dict:
    """The DEM setting of a run: its scene file's name (the scene minus the seed), the rank count,
    and the values that define the physics (to check that runs grouped together agree)."""
    scene_file = rj.scene_file or rj.scene or Path(run).name
    d_p = float(rj.require("d_p"))
    return {"scene": Path(scene_file).stem, "ranks": int(complete.require("ranks")),
            "timestep_fraction_tc": float(rj.require("timestep_fraction_tc")),
            "L_dp": round(float(rj.require("L")) / d_p, 6), "L_y_dp": round(float(rj.require("L_y")) / d_p, 6),
            "H_dp": round(float(rj.require("H")) / d_p, 6),
            "shear_s": round(rj.shear_s, 6) if rj.shear_s is not None else None,
            "V_m_s": float(rj.require("V"))}


def score_run(run: Path, bridge_stride: int = 1) -> dict:
    """Every score of one run (see the module docstring); SI cost, d_p lengths."""
    run = Path(run)
    rj = RunRecord.from_json(layout.run_json(run))
    complete = CompletionRecord.from_json(layout.dem_complete(run))
    d_p, H_bed = (float(v) for v in rj.require("d_p", "H_bed"))
    fit = fit_scores(run, d_p, H_bed)
    seed = complete.seed if "seed" not in complete.absent else rj.seed
    out = {"run": run.name, "seed": int(seed or 0),
           "setting": setting_of(rj, complete, run)}
    out.update({k: v for k, v in fit.items() if k not in ("W_z_dp", "z_dp")})
    out.update(calibration_scores(run))
    out.update(band_centre_row_scores(run, rj, fit))
    out.update(bridge_scores(run, rj, bridge_stride))
    steps = complete.require("steps")
    ps = float(complete.atoms) * float(steps)
    out.update({"liquid_drift_max_rel": float(complete.require("liquid_drift_max_rel")),
                "wall_s": float(complete.wall_time_s), "particle_steps": ps,
                "particle_steps_per_s": float(complete.require("particle_steps_per_s")),
                "atoms": int(complete.atoms), "steps": int(steps),
                "load_avg_1_5_15": (complete.machine or {}).get("load_avg_1_5_15")})
    return out
