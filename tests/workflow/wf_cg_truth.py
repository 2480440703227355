# SPDX-License-Identifier: GPL-2.0-or-later
"""A synthetic run whose 'DEM' field is a continuum truth coarse-grained like a real run.

The truth: the full model (3.1), paper convention, C = C_true, from a uniform Q0 with 2 %
cell noise, on a grid (80 x 36) other than the calibration's.  Each dump time's field is
deposited on a whole-cell CG grid with the CG's own kernel (coarse_grain.kernel.deposit: the
half cell at +-x, Gaussian w = 1 d_p, mirror at the grid edges, which lie 2.15 d_p under the
plate, 2.15 d_p beyond the side walls and 3 d_p above the surface, as a wetshear CG grid does),
averaged over windows of 5 dumps, plus particle-like CG noise (random +- masses deposited with
the same kernel, so correlated over w).  fields.h5 carries the kernel attributes `wetshear cg`
writes, run.json the dump steps; no burst (micro cannot run on it).
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import h5py
import numpy as np
from scipy.special import erf

from coarse_grain.grid import Grid
from coarse_grain.kernel import deposit
from continuum.grid import centres
from workflow.analysis.continuum_setup import ContinuumSetup, solve_setup
from workflow.analysis.units import Scales

D_P, V_SI, W_TOP_SI = 1e-3, 0.05, 3e-3
LX, H, W_TOP, ALPHA = 10.0, 6.0, 3.0, 0.6
DT, DUMP_EVERY, SHEAR_STEP, N_DUMPS, WINDOW = 1e-4, 700, 1000, 35, 5
CG = dict(x_lo=-12.15, x_hi=12.15, z_lo=-2.15, z_hi=H + 3.0, nx=160, nz=74)


def make_cg_run(run: Path, *, C_true: float = 0.3, noise: float = 0.01, Q0: float = 0.01, seed: int = 2,
                nx: int = 80, nz: int = 36) -> Path:
    """Write run.json, complete.json, cg/fields.h5, cg/fit.json of the coarse-grained truth; the
    CG noise has an RMS of about ``noise`` Q0 per window."""
    from continuum.profiles import band_width, shear_rate

    sc = Scales(d_p=D_P, V=V_SI, W_top=W_TOP_SI)
    rng = np.random.default_rng(seed)
    x, z = centres(nx, LX), centres(nz, H)
    W = band_width(z, W_top=W_TOP, H=H, alpha=ALPHA, W_min=1.5)
    g = shear_rate(x[None, :], W[:, None], V=sc.V_nd, convention="paper")
    Qi = Q0 * (1 + 0.02 * rng.standard_normal((nz, nx)))
    steps = SHEAR_STEP + DUMP_EVERY * np.arange(N_DUMPS)
    t_shear = SHEAR_STEP * DT
    t_nd = sc.time_to_nd(steps * DT - t_shear)
    st = ContinuumSetup(x=x, z=z, gdot=g, Q_init=Qi, Q0=Q0, V=sc.V_nd, Lx=LX, H=H, W_top=W_TOP, H_fit=H,
                        alpha=ALPHA, W_min=1.5, convention="paper", initial="dem")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Q = np.asarray(solve_setup(st, t_nd, C_liq=C_true, rtol=1e-6).Q)     # (N_DUMPS, nz, nx)
    grid = Grid(CG["x_lo"], CG["x_hi"], CG["z_lo"], CG["z_hi"], CG["nx"], CG["nz"], 1.0)
    X, Z = np.meshgrid(x, z)
    px = np.concatenate([X.ravel(), -X.ravel()])
    pz = np.concatenate([Z.ravel(), Z.ravel()])
    area = (LX / nx) * (H / nz)
    # the window mean of the deposits = the deposit of the window mean (deposit is linear)
    Qcg = np.array([deposit(px, pz, np.tile((Q[k0:k0 + WINDOW].mean(axis=0) * area).ravel(), 2)[:, None], grid,
                            1.0)[0] for k0 in range(0, N_DUMPS, WINDOW)])
    # particle-like noise: +- masses at random points of the bed, deposited with the same kernel
    n_pts = 1500
    bed = (grid.z > 1) & (grid.z < H - 1)
    for w in range(1, Qcg.shape[0]):
        xs, zs = rng.uniform(-LX, LX, n_pts), rng.uniform(0, H, n_pts)
        N = deposit(xs, zs, rng.standard_normal(n_pts)[:, None], grid, 1.0)[0]
        Qcg[w] += N * (noise * Q0 / np.sqrt(np.mean(N[bed] ** 2)))
    groups = [np.arange(a, min(a + WINDOW, N_DUMPS)) for a in range(0, N_DUMPS, WINDOW)]
    c_step = np.array([0.5 * (steps[gg[0]] + steps[gg[-1]]) for gg in groups])
    x_full, z_cg = grid.x * D_P, grid.z * D_P
    Wz = np.interp(np.clip(grid.z, 0, H), z, W)
    vy = 0.5 * V_SI * erf(x_full[None, :] / (Wz[:, None] * D_P))
    (run / "dem").mkdir(parents=True, exist_ok=True)
    (run / "cg").mkdir(parents=True, exist_ok=True)
    (run / "dem" / "run.json").write_text(json.dumps({
        "scene": run.name, "units": "SI", "d_p": D_P, "V": V_SI, "L": 2 * LX * D_P, "H_bed": H * D_P, "Q0": Q0,
        "dt": DT, "shear_start_time": t_shear, "bridges_columns": None, "dump_steps": steps.tolist()}))
    (run / "dem" / "complete.json").write_text(json.dumps({"wall_time_s": 1.0, "atoms": 1000,
                                                            "liquid_drift_max_rel": 1e-13}))
    with h5py.File(run / "cg" / "fields.h5", "w") as f:
        f["x"], f["z"], f["t"], f["step"] = x_full, z_cg, c_step * DT, c_step
        f["Q"], f["vy"] = Qcg, np.repeat(vy[None], Qcg.shape[0], 0)
        f["scalars/n_snapshots"] = np.array([gg.size for gg in groups], float)
        f.attrs.update({"t_unit": "s", "dt": DT, "kernel": "gaussian", "kernel_width": D_P, "kernel_cut": 3.0,
                        "wall_treatment": "mirror", "x_lo": CG["x_lo"] * D_P, "x_hi": CG["x_hi"] * D_P,
                        "z_lo": CG["z_lo"] * D_P, "z_hi": CG["z_hi"] * D_P, "nx": CG["nx"], "nz": CG["nz"],
                        "x_mid": 0.0, "half": False, "periodic_x": False, "periodic_z": False, "window": WINDOW})
    (run / "cg" / "fit.json").write_text(json.dumps({
        "W": (W * D_P).tolist(), "z": (z * D_P).tolist(), "W_top": W_TOP * D_P, "H": H * D_P, "alpha": ALPHA,
        "W_top_err": 0.01 * D_P, "H_err": 0.02 * D_P, "alpha_err": 0.01}))
    return run
