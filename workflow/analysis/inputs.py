# SPDX-License-Identifier: GPL-2.0-or-later
"""Load what the validation needs from one DEM run, converted to non-dimensional units.

Inputs (SI, see workflow/layout.py): dem/run.json (scene values), cg/fields.h5 (coarse-grained
fields over the cell), cg/fit.json (erf fits of v_y -> W(z) and the (2.1) parameters).
Output: a ``DemData`` in the units of docs/model.md §2 (``workflow.analysis.units.Scales``), with Q folded onto
the half cell x >= 0 (the cell is mirror symmetric about the slit, docs/model.md §2) and time counted
from the start of shearing.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from coarse_grain.smoothing import fold
from continuum.grid import bulk_rows
from workflow import layout
from workflow.analysis.compare import SURFACE_MARGIN, WALL_MARGIN
from workflow.records import FitRecord, RunRecord
from workflow.analysis.units import Scales
from workflow.errors import UserError


def _need(path: Path, what: str) -> Path:
    if not path.exists():
        raise UserError(f"{path}: missing ({what}); run the earlier pipeline stage first")
    return path


@dataclass
class DemData:
    """One DEM run in non-dimensional units (lengths / d_p, time * gdot_c^s)."""

    scales: Scales
    x: np.ndarray            # (nx,) half-cell centres, x >= 0
    z: np.ndarray            # (nz,) heights of the CG rows inside the bed
    t: np.ndarray            # (nt,) time since shear start; t[0] is the initial state
    Q: np.ndarray            # (nt, nz, nx) liquid content, folded onto x >= 0
    Q0: float                # mean liquid content of the initial state in the bulk
    V: float                 # V* (shear velocity)
    Lx: float                # half-cell width L/2
    H: float                 # bed (filling) height
    W_top: float             # fit of (2.1), non-dimensional
    z0: float                # origin of the (2.1) fit's z (fit.json z0), non-dimensional
    band_fit_ok: bool        # the (2.1) fit is physically sensible (band_fit_sane)
    band_fit_note: str
    H_fit: float
    alpha: float
    fit_err: dict            # W_top_err, H_err, alpha_err
    W_z: np.ndarray          # measured W(z) of the erf fits
    W_zz: np.ndarray         # heights of W_z
    t_si: np.ndarray         # snapshot times in s (absolute, as in fields.h5)
    paths: dict = field(default_factory=dict)
    raw: dict = field(default_factory=dict)   # SI arrays kept for figures (x_full, vy)
    phi: np.ndarray | None = None             # (nt, nz, nx) solid fraction as Q (None: not in fields.h5)


def measured_band(fit: FitRecord) -> tuple[np.ndarray, np.ndarray]:
    """The erf-fit widths W(z) of a fit.json that are finite and positive, as (W, z) in its
    length unit, z from the floor (fit.json heights, like the (2.1) fit's, are measured from z0)."""
    W, z = fit.heights()
    ok = np.isfinite(W) & np.isfinite(z) & (W > 0) if W.size == z.size else np.zeros(0, bool)
    return W[ok], z[ok] + fit.origin


def fit_settings(fit: FitRecord) -> dict:
    """The fit_shear_band settings a fit.json records (z0, deconvolution, the (2.1) fit's z_min),
    to fit the same run again on other windows (workflow.analysis.forecast, workflow.reference)."""
    return {"z0": fit.origin, "deconvolve": bool(fit.deconvolved), "z_min": fit.band_fit_z_min}


def surface_width(W_meas: np.ndarray, z_meas: np.ndarray, H_bed: float) -> float:
    """The measured band width near the surface (at 0.9 H_bed): what stands in for W_top when
    the (2.1) fit is unusable (same length unit as the arguments)."""
    return float(np.interp(0.9 * H_bed, z_meas, W_meas))


def band_fit_sane(W_top, H_fit, alpha, H_bed, W_meas, z_meas) -> tuple[bool, str]:
    """Whether the (2.1) parameters describe the measured band: 0 < alpha <= 1.5, H_fit within
    [0.5, 3] H_bed, W_top within [0.5, 2] x the largest measured W (all SI)."""
    if not (0 < alpha <= 1.5):
        return False, f"alpha = {alpha:.3g} outside (0, 1.5]"
    if not (0.5 * H_bed <= H_fit <= 3 * H_bed):
        return False, f"H = {H_fit:.3g} m outside [0.5, 3] x the bed height {H_bed:.3g} m"
    if W_meas.size and not (0.5 <= W_top / W_meas.max() <= 2):
        return False, f"W_top = {W_top:.3g} m vs measured max W = {W_meas.max():.3g} m"
    return True, "ok"


#: how far below zero a Q value may lie, relative to the largest |Q|: a field of `wetshear cg` is a
#: sum of non-negative volumes, >= 0 to the round-off of the shares' wall-bridge parts (1e-9,
#: coarse_grain.fields.SHARE_RTOL); a field made otherwise (a continuum solution with CG-like
#: noise, as the workflow tests' synthetic runs, 5e-5) may dip by its noise.  1e-3 leaves both and
#: refuses a field of the wrong sign
Q_NEGATIVE_RTOL = 1e-3


def check_liquid_sign(path: Path, Q: np.ndarray, x: np.ndarray, z: np.ndarray) -> None:
    """UserError when the liquid content Q (nt, nz, nx) is negative beyond round-off, naming the
    first window and cell: a liquid volume cannot be, and a negative field is not "a dry run"."""
    scale = float(np.max(np.abs(Q))) if Q.size else 0.0
    bad = Q < -Q_NEGATIVE_RTOL * scale
    if bad.any():
        k, i, j = (int(v) for v in np.unravel_index(int(np.argmax(bad)), Q.shape))
        raise UserError(f"{path}: dataset Q is negative in {int(bad.sum())} cells (first: window {k}, z = "
                        f"{float(z[i]):.4g} m, x = {float(x[j]):.4g} m, Q = {float(Q[k, i, j]):.4g}; largest |Q| "
                        f"{scale:.4g}): a liquid content cannot be; the file is damaged, coarse-grain the run again")


def load(run: Path, fit: FitRecord | None = None, fit_source: str | None = None) -> DemData:
    """Read run.json, cg/fields.h5 and cg/fit.json of ``run`` and convert them (docs/model.md §2).

    ``fit``: a W(z) fit to use instead of the run's own (one fitted on other windows or another
    run: workflow.analysis.forecast), named ``fit_source`` in errors and paths."""
    import h5py

    run = Path(run)
    rj_path = layout.run_json(run)
    rj = RunRecord.from_json(rj_path)
    if fit is None:
        fit_path = layout.fit_file(run)
        fit = FitRecord.from_json(fit_path)
    else:
        fit_path = Path(fit_source or "fit (given)")
    cg_path = _need(layout.cg_file(run), "coarse-grained fields; run `wetshear cg RUN_DIR`")

    d_p, V, L, H, t_shear = rj.require("d_p", "V", "L", "H_bed", "shear_start_time")
    for k in ("W_top", "H", "alpha"):
        if getattr(fit, k) is None or not np.isfinite(float(getattr(fit, k))):
            raise UserError(f"{fit_path}: missing or non-finite field {k!r}")
    W_top = float(fit.W_top)
    W_list, Wz = measured_band(fit)
    z0 = fit.origin
    sane, why = band_fit_sane(W_top, float(fit.H), float(fit.alpha), H - z0, W_list, Wz)
    if not sane and W_list.size < 3:
        raise UserError(f"{fit_path}: the (2.1) fit is unusable ({why}) and fewer than 3 measured W(z) values")
    # the time scale uses W_top (docs/model.md §2): the (2.1) value, or the measured W near the surface
    W_scale = W_top if sane else surface_width(W_list, Wz, H)
    scales = Scales(d_p=d_p, V=V, W_top=W_scale)

    from coarse_grain.hdf5 import check_axis, check_numbers, check_window

    try:
        with h5py.File(cg_path, "r") as f:
            missing = [k for k in ("x", "z", "t", "Q") if k not in f]
            if missing:
                raise UserError(f"{cg_path}: missing dataset(s) {', '.join(missing)}")
            x_full = f["x"][()]
            z_all = f["z"][()]
            t_all = f["t"][()]
            Q_all = f["Q"][()]
            vy = f["vy"][()] if "vy" in f else None
            phi_all = f["solid_fraction"][()] if "solid_fraction" in f else None
            t_unit = str(f.attrs.get("t_unit", "s"))
            attrs = dict(f.attrs)
    except OSError as exc:
        raise UserError(f"{cg_path}: cannot read HDF5 ({exc})") from None
    # what the analysis would otherwise misread (docs/coarse_graining.md, "HDF5 schema"): text for
    # numbers, a reversed or uneven axis (a mirrored field: migration read as inward), a window of 0
    try:
        for name, data in (("t", t_all), ("Q", Q_all), ("vy", vy), ("solid_fraction", phi_all)):
            if data is not None:
                check_numbers(cg_path, name, data)
        check_axis(cg_path, "x", x_full, attrs.get("dx"))
        check_axis(cg_path, "z", z_all, attrs.get("dz"))
        check_window(cg_path, attrs)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if t_unit == "timestep":             # CG written without dt: convert with the run's time step
        t_all = t_all * rj.require("dt")
    if Q_all.shape != (t_all.size, z_all.size, x_full.size):
        raise UserError(f"{cg_path}: dataset Q has shape {Q_all.shape}, expected (nt, nz, nx) = "
                        f"{(t_all.size, z_all.size, x_full.size)}")
    if not np.all(np.isfinite(Q_all)):
        raise UserError(f"{cg_path}: dataset Q holds non-finite values")
    check_liquid_sign(cg_path, Q_all, x_full, z_all)
    if not (np.all(np.isfinite(t_all)) and np.all(np.diff(t_all) > 0)):
        bad = int(np.argmax(~(np.diff(t_all) > 0))) if t_all.size > 1 else 0
        raise UserError(f"{cg_path}: dataset t is not increasing (window {bad + 1}: {t_all[bad + 1] if t_all.size > 1 else t_all[0]!r} "
                        f"after {t_all[bad]!r}); the windows are out of order or damaged: coarse-grain the run again")

    # initial state = last snapshot at or before the start of shearing (else the first one)
    before = np.nonzero(t_all <= t_shear + 1e-12)[0]
    i0 = int(before[-1]) if before.size else 0
    t_origin = t_shear if before.size else float(t_all[0])
    keep = np.arange(i0, t_all.size)
    if keep.size < 2:
        raise UserError(f"{cg_path}: needs at least one snapshot after the initial state "
                        f"(shear starts at {t_shear} s; snapshot times {t_all.tolist()})")
    t_nd = scales.time_to_nd(np.concatenate([[t_origin], t_all[keep[1:]]]) - t_origin)

    rows = (z_all >= 0) & (z_all <= H + 1e-12)
    if rows.sum() < 3:
        raise UserError(f"{cg_path}: fewer than 3 CG rows inside the bed 0 <= z <= H = {H} m")
    xh, Qh = fold(x_full, Q_all[keep][:, rows, :])     # mirror symmetry about the slit
    inside = xh <= L / 2 * (1 + 1e-9)         # the free cell only (the CG grid may cover the walls)
    if inside.sum() < 4:
        raise UserError(f"{cg_path}: fewer than 4 CG columns inside the cell |x| <= L/2 = {L / 2} m")
    xh, Qh = xh[inside], Qh[..., inside]
    phih = None
    if phi_all is not None and phi_all.shape == Q_all.shape:
        phih = fold(x_full, phi_all[keep][:, rows, :])[1][..., inside]
    x_nd = scales.length_to_nd(xh)
    z_nd = scales.length_to_nd(z_all[rows])

    # Q0: mean of the initial state in the bulk (SURFACE_MARGIN from plate and surface, WALL_MARGIN
    # from the side wall: the glued wall layer plus the kernel reach)
    Hn, Lxn = scales.length_to_nd(H), scales.length_to_nd(L / 2)
    bz = bulk_rows(z_nd, Hn, SURFACE_MARGIN)
    bx = x_nd <= Lxn - WALL_MARGIN
    if not bz.any() or not bx.any():
        bz, bx = np.ones_like(z_nd, bool), np.ones_like(x_nd, bool)
    Q0 = float(Qh[0][np.ix_(bz, bx)].mean())
    if not Q0 > 0:      # Q >= 0 (check_liquid_sign): no liquid in the bulk
        raise UserError(f"{cg_path}: the initial state holds no liquid in the bulk (mean Q = {Q0}); a dry run "
                        "cannot calibrate C_liq")

    errs = {k: fit.error(k) or float("nan") for k in ("W_top", "H", "alpha")}
    return DemData(
        scales=scales, x=x_nd, z=z_nd, t=t_nd, Q=Qh, Q0=Q0, V=scales.V_nd, Lx=Lxn, H=Hn,
        W_top=scales.length_to_nd(W_top), z0=scales.length_to_nd(z0), band_fit_ok=sane, band_fit_note=why, H_fit=scales.length_to_nd(float(fit.H)),
        alpha=float(fit.alpha),
        fit_err={"W_top_err": errs["W_top"] / d_p, "H_err": errs["H"] / d_p, "alpha_err": errs["alpha"]},
        W_z=W_list / d_p, W_zz=Wz / d_p, t_si=t_all[keep],
        paths={"run_json": str(rj_path), "fit": str(fit_path), "cg": str(cg_path)},
        raw={"x_full_m": x_full, "z_m": z_all, "vy_m_s": vy, "t_all_s": t_all, "t_shear_s": t_shear},
        phi=phih,
    )
