# SPDX-License-Identifier: GPL-2.0-or-later
"""Re-derive a run's fit.json and calibration.json from its (shipped) fields, and compare.

The settings are the ones the originals record: fit.json's z0, deconvolved and band_fit_z_min
(the pipeline's `wetshear fit RUN`, otherwise defaults); calibration.json's continuum set-up
(grid, W_min, convention, initial state, W(z) profile), search bounds, margin and bootstrap
sample count (the C grid of 320 scaled times is the calibration's default).  "Agree" means
within a relative tolerance of one unit in the last digit the report shows (TOLERANCES).
"""
from __future__ import annotations

import math
import shutil
from pathlib import Path

from workflow import layout
from workflow.records import CalibrationRecord, FitRecord
from workflow.errors import UserError

#: compared number -> relative tolerance (the report shows W_top, H, alpha, C* with 4
#: significant digits, the uncertainties with 2, the rms residual with 3)
TOLERANCES = {
    "fit.W_top": 1e-4, "fit.H": 1e-4, "fit.alpha": 1e-4,
    "fit.W_top_err": 1e-2, "fit.H_err": 1e-2, "fit.alpha_err": 1e-2,
    "calibration.C_liq": 1e-4, "calibration.C_liq_err": 1e-2, "calibration.rms_residual": 1e-3,
}


def stage_run(where: Path, scene: str, files: dict[str, Path], timings: Path | None = None) -> Path:
    """A run directory ``where/scene`` laid out (layout.reference_files) from shipped ``files``
    (shipped name -> path; fields.h5 is linked, the JSON files copied); returns it."""
    run = Path(where) / scene
    targets = {**layout.reference_files(run), **layout.reference_optional_files(run)}
    for name, src in files.items():
        dst = targets[name]
        dst.parent.mkdir(parents=True, exist_ok=True)
        if name == "fields.h5":
            dst.symlink_to(Path(src).resolve())
        else:
            shutil.copyfile(src, dst)
    if timings is not None and Path(timings).is_dir():
        layout.timings_dir(run).mkdir(parents=True, exist_ok=True)
        for p in sorted(Path(timings).glob("*.json")):
            shutil.copyfile(p, layout.timing_file(run, p.stem))
    return run


def stage_reference(where: Path, ref: Path, scene: str | None = None) -> Path:
    """The shipped directory ``ref`` laid out as a run under ``where`` once its files match the
    checksums of its export.json (workflow.reference.verify: UserError naming a changed file)."""
    from workflow.reference.verify import verify

    man = verify(ref)
    names = [n for n in layout.reference_files(Path("x")) if n != "metrics.json"]
    missing = [n for n in names if not (Path(ref) / n).is_file()]
    if missing:
        raise UserError(f"{Path(ref) / missing[0]}: missing; not a shipped reference directory "
                        "(`wetshear export RUN DEST` writes one)")
    names += [n for n in layout.reference_optional_files(Path("x")) if (Path(ref) / n).is_file()]
    return stage_run(Path(where), scene or layout.check_name(str(man.get("scene") or Path(ref).name)),
                     {n: Path(ref) / n for n in names}, timings=Path(ref) / "timings")


def rederive_fit(run: Path, fit_ref: dict) -> dict:
    """fit.json of ``run``'s cg/fields.h5 with the settings ``fit_ref`` records (written to the
    run's cg/fit.json)."""
    from coarse_grain.fits import fit_shear_band
    from coarse_grain.hdf5 import read_fields
    from workflow.analysis.inputs import fit_settings
    from workflow.atomic import write_json

    cg = read_fields(layout.cg_file(run))
    settings = fit_settings(FitRecord.from_dict(fit_ref, "the reference fit.json"))
    fit = FitRecord.of(fit_shear_band(cg, **settings), layout.cg_file(run)).to_json()
    write_json(layout.fit_file(run), fit)
    return fit


def rederive_calibration(run: Path, cal_ref: CalibrationRecord) -> dict:
    """calibration.json of ``run`` (its cg/fields.h5 and cg/fit.json) with the settings
    ``cal_ref`` records: the continuum set-up and the convention the fit was solved in
    (``fit_convention``, else the set-up's), the bounds, margin, bootstrap count and the
    kernel smoothing of the continuum; only the field estimator (C_liq itself; the others
    need the DEM dumps, which are not shipped)."""
    import inspect

    from workflow.analysis.calibrate import calibrate
    from workflow.analysis.inputs import load

    st = cal_ref.setup
    kw = dict(nx=st.nx, nz=st.nz, W_min=st.W_min, convention=cal_ref.fit_convention or st.convention,
              initial=st.initial, profile=st.profile, c_lo=cal_ref.bounds[0], c_hi=cal_ref.bounds[1],
              n_boot=cal_ref.fit.bootstrap_samples, margin=cal_ref.margin)
    params = inspect.signature(calibrate).parameters
    if "smooth" in params and cal_ref.smoothing:
        kw["smooth"] = bool(cal_ref.smoothing.get("requested", True))
    if "estimators" in params:
        kw["estimators"] = ("field",)
    if "run_dir" in params:
        kw["run_dir"] = Path(run)
    if cal_ref.t_range:                 # a calibration on a window (--t-range, --calibrate-until)
        kw["t_range"] = tuple(cal_ref.t_range)
    return calibrate(load(run), **kw).to_json()


def _number(d: dict, dotted: str):
    v = d
    for part in dotted.split("."):
        v = v.get(part) if isinstance(v, dict) else None
    return v


def compare(ref_fit: dict, new_fit: dict, ref_cal: dict, new_cal: dict) -> dict:
    """name -> {"reference", "rederived", "rel_diff", "tol", "ok"} for every TOLERANCES entry."""
    out = {}
    srcs = {"fit": (ref_fit, new_fit),
            "calibration": ({**ref_cal, "rms_residual": ref_cal["fit"]["rms_residual"]},
                            {**new_cal, "rms_residual": new_cal["fit"]["rms_residual"]})}
    for name, tol in TOLERANCES.items():
        which, key = name.split(".", 1)
        a, b = _number(srcs[which][0], key), _number(srcs[which][1], key)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (a, b)):
            out[name] = {"reference": a, "rederived": b, "rel_diff": None, "tol": tol, "ok": a == b}
            continue
        rel = abs(a - b) / abs(a) if a else abs(b)
        out[name] = {"reference": a, "rederived": b, "rel_diff": rel, "tol": tol, "ok": rel <= tol}
    return out


def rederive_and_compare(where: Path, scene: str, files: dict[str, Path], ref_fit: dict, ref_cal: dict) -> dict:
    """Stage ``files`` (needs fields.h5 and run.json) under ``where``, re-derive fit and
    calibration, compare with ``ref_fit`` / ``ref_cal``."""
    run = stage_run(where, scene, {k: files[k] for k in ("fields.h5", "run.json")})
    new_fit = rederive_fit(run, ref_fit)
    ref = CalibrationRecord.from_dict(ref_cal, Path(where) / "reference calibration.json")
    new_cal = rederive_calibration(run, ref)
    return compare(ref_fit, new_fit, ref_cal, new_cal)
