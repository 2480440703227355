# SPDX-License-Identifier: GPL-2.0-or-later
"""A synthetic run directory whose 'DEM' data is a continuum solution with a known C_liq.

Writes dem/run.json, dem/complete.json, cg/fields.h5 (whole cell, mirrored about x = 0, SI)
and cg/fit.json in the formats of the DEM and CG stages, so every later stage of the
workflow runs on it in seconds.  Truth: the full model (3.1), erf convention, from a slightly
noisy initial state, plus optional noise on every later snapshot.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import h5py
import numpy as np
from scipy.special import erf

from continuum.grid import centres
from workflow.analysis.continuum_setup import ContinuumSetup, solve_setup
from workflow.analysis.units import Scales

D_P, V_SI, W_TOP_SI = 1e-3, 0.05, 3e-3
LX, H, W_TOP, ALPHA = 12.0, 6.0, 3.0, 0.88


def make_run(run: Path, *, C_true: float = 2.0, noise: float = 0.002, nx: int = 60, nz: int = 24,
             times=None, Q0: float = 0.01, seed: int = 1) -> Path:
    from continuum.profiles import band_width, shear_rate

    sc = Scales(d_p=D_P, V=V_SI, W_top=W_TOP_SI)
    rng = np.random.default_rng(seed)
    x, z = centres(nx, LX), centres(nz, H)
    W = band_width(z, W_top=W_TOP, H=H, alpha=ALPHA, W_min=1.5)
    g = shear_rate(x[None, :], W[:, None], V=sc.V_nd, convention="erf")
    Qi = Q0 * (1 + 0.02 * rng.standard_normal((nz, nx)))
    t = np.linspace(0, 12, 7) if times is None else np.asarray(times, float)
    st = ContinuumSetup(x=x, z=z, gdot=g, Q_init=Qi, Q0=Q0, V=sc.V_nd, Lx=LX, H=H, W_top=W_TOP, H_fit=H,
                        alpha=ALPHA, W_min=1.5, convention="erf", initial="dem")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Q = np.asarray(solve_setup(st, t, C_liq=C_true, rtol=1e-6).Q)   # a truth tighter than the fit
    Q[1:] += noise * Q0 * rng.standard_normal(Q[1:].shape)
    np.maximum(Q, 0.0, out=Q)        # a liquid content is never negative (the fields' own check refuses it)
    t_shear = 0.5
    t_si = t_shear + sc.time_to_si(t)
    x_full = np.concatenate([-x[::-1], x]) * D_P
    Q_full = np.concatenate([Q[..., ::-1], Q], axis=-1)
    vy = 0.5 * V_SI * erf(x_full[None, :] / (W[:, None] * D_P))
    vy = np.repeat(vy[None], t.size, 0)
    (run / "dem").mkdir(parents=True, exist_ok=True)
    (run / "cg").mkdir(parents=True, exist_ok=True)
    (run / "dem" / "run.json").write_text(json.dumps({
        "scene": run.name, "units": "SI", "d_p": D_P, "V": V_SI, "L": 2 * LX * D_P, "H": H * D_P,
        "H_bed": H * D_P, "Q0": Q0, "dt": 1e-5, "shear_start_time": t_shear, "bridges_columns": None}))
    (run / "dem" / "complete.json").write_text(json.dumps({"wall_time_s": 12.5, "atoms": 1000,
                                                            "liquid_drift_max_rel": 1e-13}))
    with h5py.File(run / "cg" / "fields.h5", "w") as f:
        f["x"], f["z"], f["t"] = x_full, z * D_P, t_si
        f["Q"], f["vy"] = Q_full, vy
        f.attrs["t_unit"] = "s"
    (run / "cg" / "fit.json").write_text(json.dumps({
        "W": (W * D_P).tolist(), "z": (z * D_P).tolist(), "W_top": W_TOP * D_P, "H": H * D_P, "alpha": ALPHA,
        "W_top_err": 0.01 * D_P, "H_err": 0.02 * D_P, "alpha_err": 0.01}))
    return run
