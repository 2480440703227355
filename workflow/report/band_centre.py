# SPDX-License-Identifier: GPL-2.0-or-later
"""The band-centre liquid D(t) of a run's calibrated continuum against its DEM, the score that
stands beside x_c in the report (docs/workflow.md, "Transport laws"): D(t) = <Q/Q0> over
|x| < W(z)/sqrt(2), 1 d_p from plate and surface (the drain estimator's region), the continuum
seen through the CG kernel and windows as the forecast sees it (workflow.analysis.forecast)."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def band_centre(run: Path, dem, cal_record) -> dict | None:
    """{"D_dem", "D_model" (per window), "mean_abs_error" (windows after the first), "D_dem_last",
    "D_model_last", "law"} or None when no CG point lies in the band centre."""
    from workflow.analysis.compare import SURFACE_MARGIN
    from workflow.analysis.continuum_runs import calibrated_setup
    from workflow.analysis.estimators.drain import centre_mask, curve
    from workflow.analysis.forecast import smoothed_forecast

    setup = calibrated_setup(dem, cal_record, run)
    m = centre_mask(dem.x, dem.z, setup.W_at(dem.z), dem.H, SURFACE_MARGIN)
    if not m.any():
        return None
    D_dem = curve(dem.Q, m, dem.Q0)
    D_mod = curve(smoothed_forecast(dem, run, setup, cal_record.C_liq), m, dem.Q0)
    return {"D_dem": D_dem.tolist(), "D_model": D_mod.tolist(), "t": np.asarray(dem.t, float).tolist(),
            "mean_abs_error": float(np.mean(np.abs(D_mod[1:] - D_dem[1:]))) if D_dem.size > 1 else None,
            "D_dem_last": float(D_dem[-1]), "D_model_last": float(D_mod[-1]), "law": setup.law,
            "law_params": dict(setup.law_params), "units": "Q/Q0; t non-dimensional (docs/model.md §2)",
            "region": f"|x| < W(z)/sqrt(2), {SURFACE_MARGIN:g} <= z <= H - {SURFACE_MARGIN:g} (d_p)"}
