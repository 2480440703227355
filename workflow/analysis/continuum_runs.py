# SPDX-License-Identifier: GPL-2.0-or-later
"""The calibrated continuum runs of one DEM run (pipeline stage continuum/calibrated.h5).

Full model (3.1) with the calibrated C_liq at the DEM snapshot times and on a fine time
series; simplified model (5.1) and the analytical drift / diffusion solutions (docs/model.md §2,
drift + diffusion split) at the comparison heights.  Everything non-dimensional; the file
records the scales (workflow.analysis.units) as attributes.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.analysis.continuum_setup import build_setup, solve_setup
from workflow.analysis.compare import default_heights, nearest_rows, row_baseline
from workflow.analysis.inputs import load
from workflow.records import CalibrationRecord
from workflow.atomic import atomic_path, dumps
from workflow.errors import UserError

N_FINE = 49


def load_calibration(run: Path) -> CalibrationRecord:
    """calibrate/calibration.json of ``run`` (UserError naming the file and field if it is not
    what `wetshear calibrate` writes)."""
    return CalibrationRecord.from_json(layout.calibration_file(run))


def calibrated_setup(dem, cal: CalibrationRecord, run: Path | None = None):
    """The continuum problem of ``dem`` rebuilt with the settings recorded by the calibration
    (its transport law too, with the law's data measured again from ``run``)."""
    from continuum import laws
    from continuum.grid import centres as cell_centres
    from workflow.analysis.law_data import law_data

    st = cal.setup
    law = st.law or laws.DEFAULT
    if run is None and laws.get(law).needs and dem.paths.get("run_json"):
        run = Path(dem.paths["run_json"]).parent.parent          # RUN/dem/run.json
    data = law_data(law, run, dem, cell_centres(st.nz, dem.H))
    return build_setup(dem, nx=st.nx, nz=st.nz, W_min=st.W_min, convention=st.convention,
                       initial=st.initial, profile=st.profile, law=law, law_params=st.law_params or {},
                       law_data=data)


def run_calibrated(run: Path) -> Path:
    """Solve every calibrated continuum tier for ``run`` and write continuum/calibrated.h5."""
    import h5py
    from continuum.analytic import diffusion_solution, drift_solution
    from continuum.profiles import shear_rate
    from continuum.solvers import solve_simplified

    run = Path(run)
    dem = load(run)
    cal = load_calibration(run)
    setup = calibrated_setup(dem, cal, run)
    C = cal.C_liq
    t_fine = np.linspace(0.0, float(dem.t[-1]), N_FINE)
    walls = {}
    t0 = time.perf_counter()
    res_dem = solve_setup(setup, dem.t, C_liq=C)
    res_fine = solve_setup(setup, t_fine, C_liq=C)
    walls["full"] = time.perf_counter() - t0

    heights = [float(dem.z[r]) for r in nearest_rows(dem.z, default_heights(dem.H))]
    simp, drift, diff = {}, {}, {}
    for h in heights:
        W = float(setup.W_at(h))
        q0, _ = row_baseline(dem.x, dem.Q[0, nearest_rows(dem.z, [h])[0]], dem.Lx)
        gd = np.asarray(shear_rate(setup.x, W, V=setup.V, convention=setup.convention), float)
        t1 = time.perf_counter()
        rs = solve_simplified(times=t_fine, gdot=gd, C_liq=C, Q0=q0, nx=setup.nx, Lx=setup.Lx, scheme="fast",
                              law=setup.law, law_params=setup.law_params, law_data=setup.law_data_1d(h))
        walls.setdefault("simplified", 0.0)
        walls["simplified"] += time.perf_counter() - t1
        t1 = time.perf_counter()
        dr = np.asarray(drift_solution(setup.x, t_fine, W=W, C_liq=C, V=setup.V, Q0=q0, convention=setup.convention), float)
        walls.setdefault("drift", 0.0)
        walls["drift"] += time.perf_counter() - t1
        t1 = time.perf_counter()
        df = np.asarray(diffusion_solution(setup.x, t_fine, W=W, C_liq=C, V=setup.V, Q0=q0, convention=setup.convention), float)
        walls.setdefault("diffusion", 0.0)
        walls["diffusion"] += time.perf_counter() - t1
        simp[h], drift[h], diff[h] = (np.asarray(rs.Q, float), W, q0), dr, df

    out = layout.calibrated_file(run)
    with atomic_path(out) as tmp:
        with h5py.File(tmp, "w") as f:
            f["x"], f["z"] = setup.x, setup.z
            f["t"], f["t_fine"] = dem.t, t_fine
            f["Q"], f["Q_fine"] = np.asarray(res_dem.Q), np.asarray(res_fine.Q)
            f["gdot"], f["Q_init"] = setup.gdot, setup.Q_init
            f["mass"] = np.asarray(res_dem.mass)
            for i, h in enumerate(heights):
                g = f.create_group(f"height_{i}")
                g.attrs["z"], g.attrs["W"], g.attrs["Q0"] = h, simp[h][1], simp[h][2]
                g["Q_simplified"], g["Q_drift"], g["Q_diffusion"] = simp[h][0], drift[h], diff[h]
            f.attrs["C_liq"] = C
            f.attrs["units"] = "non-dimensional (docs/model.md §2): x, z / d_p; t * gdot_c^s; Q volume fraction"
            f.attrs["scales"] = dumps(dem.scales.as_attrs())
            for k, v in dem.scales.as_attrs().items():
                f.attrs[f"scale_{k}"] = v
            f.attrs["setup"] = dumps(setup.record().to_json())  # NaN/inf -> null
            f.attrs["wall_s"] = dumps(walls)
            f.attrs["scheme"] = str(getattr(res_dem, "scheme", "fast"))
    return out


def read_calibrated(run: Path) -> dict:
    """calibrated.h5 as a dict of arrays (+ 'heights': list of dicts, 'attrs')."""
    import h5py

    path = layout.calibrated_file(run)
    if not path.exists():
        raise UserError(f"{path}: missing (calibrated continuum runs); run `wetshear continuum RUN_DIR`")
    with h5py.File(path, "r") as f:
        d = {k: f[k][()] for k in ("x", "z", "t", "t_fine", "Q", "Q_fine", "gdot", "Q_init", "mass")}
        d["heights"] = []
        i = 0
        while f"height_{i}" in f:
            g = f[f"height_{i}"]
            d["heights"].append({"z": float(g.attrs["z"]), "W": float(g.attrs["W"]), "Q0": float(g.attrs["Q0"]),
                                 "Q_simplified": g["Q_simplified"][()], "Q_drift": g["Q_drift"][()],
                                 "Q_diffusion": g["Q_diffusion"][()]})
            i += 1
        d["attrs"] = {"C_liq": float(f.attrs["C_liq"]), "wall_s": json.loads(f.attrs["wall_s"]),
                      "setup": json.loads(f.attrs["setup"]), "scales": json.loads(f.attrs["scales"])}
    return d
