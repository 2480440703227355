# SPDX-License-Identifier: GPL-2.0-or-later
"""DEM vs continuum comparison metrics (docs/model.md eqs. (4.1), (4.2) and §5), non-dimensional units.

Definitions (the keys of metrics.json, docs/workflow.md):
- heights: by default 0.45 H and 0.675 H of the bed (the paper's z = 3.6 and 5.4 for H = 8),
  each snapped to the nearest CG row;
- x_c(t), phi(t) at a height: (4.1), (4.2) with the threshold Q0_z (1 + eps_z), where Q0_z is
  the mean initial liquid content of that row and eps_z its relative standard deviation over
  x <= L/2 - 3 d_p (away from the side wall; docs/model.md eq. (4.1)); the same threshold for the DEM
  and the calibrated continuum run, which starts from the DEM initial state;
- x_c_rel_error: mean over the snapshots t > 0 of |x_c^cont - x_c^DEM| / x_c^DEM;
- phi_rel_error: the same for phi;
- profile_l2_error: RMS over the bulk x <= L/2 - 3 d_p of Q^cont - Q^DEM at the last snapshot,
  divided by Q0_z
  (the profile misfit as a fraction of the initial liquid content);
- peak locus x_c(z) at the last snapshot for every row, and the Q(x, z) difference map.
"""
from __future__ import annotations

import numpy as np

from continuum.grid import nearest
from continuum.features import accumulated_liquid, peak_location
from continuum.profiles import COMPARISON_HEIGHT_FRACTIONS
from workflow.records.heights import row_key

WALL_MARGIN = 3.0     # d_p: the glued wall layer plus the kernel's reach (3 w, w = 1 d_p)
SURFACE_MARGIN = 1.0  # d_p: the bulk rows keep this far from the bottom plate and the free surface


def default_heights(H: float) -> list[float]:
    """The paper's comparison heights 3.6 and 5.4 of H = 8, scaled to the bed height H."""
    return [f * H for f in COMPARISON_HEIGHT_FRACTIONS]


def nearest_rows(z: np.ndarray, heights) -> list[int]:
    idx = [nearest(np.asarray(z), h) for h in heights]
    return sorted(set(idx), key=idx.index)


def row_baseline(x: np.ndarray, Q_init_row: np.ndarray, Lx: float) -> tuple[float, float]:
    """Q0_z, eps_z of one row of the initial state, over the bulk x <= Lx - WALL_MARGIN."""
    bulk = x <= Lx - WALL_MARGIN
    if bulk.sum() < 2:
        bulk = np.ones_like(x, bool)
    q = Q_init_row[bulk]
    q0 = float(q.mean())
    eps = float(q.std() / q0) if q0 > 0 else 0.0
    return q0, eps


def mean_relative_error(a, b) -> float:
    """Mean of |a - b| / |b| over the entries where both are finite and b != 0 (NaN if none)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b) & (np.abs(b) > 0)
    if not ok.any():
        return float("nan")
    return float(np.mean(np.abs(a[ok] - b[ok]) / np.abs(b[ok])))


def features(x, Q, q0, eps):
    """x_c and phi of Q (..., nx) with threshold q0 (1 + eps)."""
    return (np.asarray(peak_location(x, Q, q0, eps), float),
            np.asarray(accumulated_liquid(x, Q, q0, eps), float))


def compare_fields(x, z, t, Q_dem, Q_con, Lx, heights=None, H=None) -> dict:
    """Metrics of continuum ``Q_con`` vs DEM ``Q_dem``, both (nt, nz, nx) on the DEM grid (x, z),
    snapshot 0 the initial state.  Returns plain lists/floats (JSON-ready)."""
    x, z, t = np.asarray(x, float), np.asarray(z, float), np.asarray(t, float)
    if heights is None:
        heights = default_heights(H if H is not None else z.max())
    rows = nearest_rows(z, heights)
    out = {"heights": [], "x_c_rel_error": {}, "phi_rel_error": {}, "profile_l2_error": {}, "per_height": {}}
    for r in rows:
        key = row_key(z[r])
        q0, eps = row_baseline(x, Q_dem[0, r], Lx)
        xd, pd = features(x, Q_dem[:, r], q0, eps)
        xc, pc = features(x, Q_con[:, r], q0, eps)
        b = x <= Lx - WALL_MARGIN if (x <= Lx - WALL_MARGIN).sum() >= 2 else np.ones_like(x, bool)
        l2 = float(np.sqrt(np.mean((Q_con[-1, r, b] - Q_dem[-1, r, b]) ** 2)) / q0)
        out["heights"].append(float(z[r]))
        out["x_c_rel_error"][key] = mean_relative_error(xc[1:], xd[1:])
        out["phi_rel_error"][key] = mean_relative_error(pc[1:], pd[1:])
        out["profile_l2_error"][key] = l2
        out["per_height"][key] = {"z": float(z[r]), "row": r, "Q0": q0, "eps": eps, "t": t.tolist(),
                                  "x_c_dem": xd.tolist(), "x_c_cont": xc.tolist(),
                                  "phi_dem": pd.tolist(), "phi_cont": pc.tolist()}
    # peak locus x_c(z) at the last snapshot, every row, each with its own baseline
    loc_d, loc_c = [], []
    for r in range(z.size):
        q0, eps = row_baseline(x, Q_dem[0, r], Lx)
        loc_d.append(float(features(x, Q_dem[-1, r], q0, eps)[0]) if q0 > 0 else float("nan"))
        loc_c.append(float(features(x, Q_con[-1, r], q0, eps)[0]) if q0 > 0 else float("nan"))
    out["peak_locus"] = {"z": z.tolist(), "x_c_dem": loc_d, "x_c_cont": loc_c,
                         "rel_error": mean_relative_error(loc_c, loc_d)}
    diff = Q_con[-1] - Q_dem[-1]
    q0all = float(np.mean(Q_dem[0]))
    out["field_l2_error"] = float(np.sqrt(np.mean(diff ** 2)) / q0all) if q0all > 0 else float("nan")
    return out
