# SPDX-License-Identifier: GPL-2.0-or-later
"""Speed-accuracy study of every modelling tier on one calibrated DEM run.

Every continuum tier solves the calibrated problem (C_liq, gdot(x, z) of calibration.json)
from the uniform initial state Q0 (the only one the analytical tiers can take), to the last
DEM snapshot time, and is scored at the comparison heights (compare.default_heights) and at
every DEM snapshot time t > 0 on
- x_c: mean relative error of x_c(t) (4.1),
- phi: mean relative error of phi(t) (4.2),
- profile: RMS of Q(x) - Q_ref(x) at the last time over Q0,
each the maximum over the heights, against (a) the finest continuum reference (full model,
fast scheme, finest grid) and (b) the DEM.  Cost = wall seconds measured here, on a shared
2-core machine.  The DEM tier costs its complete.json wall time.

Tiers: drift, diffusion (closed forms, docs/model.md §2 split) and drift+diffusion (their additive
combination Q_drift + Q_diff - Q0, valid for short times), simplified 1D (5.1) at two grids,
full 2D (3.1) with the fast scheme at several grids and the paper's theta scheme at coarse
grids and two time steps (skipped, saying why, when it would exceed ``max_paper_steps``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from continuum.grid import centres, interp_matrix
from workflow import layout
from workflow.analysis.cell_problem import CellProblem
from workflow.analysis.compare import (WALL_MARGIN, default_heights, features, mean_relative_error,
                                       nearest_rows, row_baseline)
from workflow.errors import UserError

#: the error measures of every tier (study.json "error_ref" / "error_dem" keys)
QUANTITIES = ("x_c", "phi", "profile")


@dataclass(kw_only=True)
class Problem(CellProblem):
    """The calibrated, non-dimensional problem every tier solves."""

    C: float
    heights: list
    t: np.ndarray                   # evaluation times (> 0)
    z_rows: np.ndarray = None       # band width W on rows (calibration's profile), interpolated
    W_rows: np.ndarray = None
    dem: dict = field(default_factory=dict)   # per height: x, Q (nt, nx) DEM, Q0_z, eps_z
    n_of_z: tuple | None = None               # (z, n) of a law that needs n_rows (law depth)

    def law_data(self, z_cells) -> dict | None:
        """The law's data on the rows ``z_cells`` (interpolated from the calibration's rows)."""
        if self.n_of_z is None:
            return None
        return {"n_rows": np.interp(np.asarray(z_cells, float), *self.n_of_z)}

    def law_data_1d(self, z: float) -> dict | None:
        return None if self.n_of_z is None else {"n": float(np.interp(z, *self.n_of_z))}

    def W(self, z):
        return np.interp(np.asarray(z, float), self.z_rows, self.W_rows)

    def gdot(self, x, z):
        from continuum.profiles import shear_rate
        return np.asarray(shear_rate(np.asarray(x)[None, :], self.W(z)[:, None], V=self.V,
                                     convention=self.convention), float)

    def gdot_max(self, z_cells):
        return float(self.gdot(np.array([0.0]), z_cells).max())


@dataclass
class TierOutput:
    """Profiles of one tier at the heights: {height: (x, Q (nt, nx))}, and its wall time."""

    name: str
    family: str
    params: dict
    wall_s: float
    profiles: dict
    info: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------
def tier_full(p: Problem, nx: int, nz: int, scheme: str, dt=None, name=None) -> TierOutput:
    from continuum.solvers import solve_full

    x, z = centres(nx, p.Lx), centres(nz, p.H)
    gd = p.gdot(x, z)
    t0 = time.perf_counter()
    res = solve_full(times=p.t, C_liq=p.C, nx=nx, nz=nz, H=p.H, gdot=gd, scheme=scheme, dt=dt,
                     law_data=p.law_data(z), **p.solve_kwargs())
    wall = time.perf_counter() - t0
    Q = np.asarray(res.Q, float)
    # linear interpolation in z to each height exactly (nearest rows would differ from grid to grid)
    Iz = interp_matrix(z, np.asarray(p.heights, float))
    prof = {h: (x, np.einsum("j,tjx->tx", Iz[i], Q)) for i, h in enumerate(p.heights)}
    info = {k: v for k, v in dict(getattr(res, "info", {}) or {}).items() if isinstance(v, (int, float, str))}
    return TierOutput(name or f"full-2D {scheme} {nx}x{nz}" + (f" dt={dt:g}" if dt else ""), f"full-{scheme}",
                      {"nx": nx, "nz": nz, "scheme": scheme, "dt": dt}, wall, prof, info)


def tier_simplified(p: Problem, nx: int) -> TierOutput:
    from continuum.solvers import solve_simplified

    x = centres(nx, p.Lx)
    prof, wall = {}, 0.0
    for h in p.heights:
        gd = p.gdot(x, np.array([h]))[0]
        t0 = time.perf_counter()
        kw = {k: v for k, v in p.solve_kwargs().items() if k not in ("W_top", "alpha", "W_min")}
        res = solve_simplified(times=p.t, gdot=gd, C_liq=p.C, nx=nx, scheme="fast", law_data=p.law_data_1d(h), **kw)
        wall += time.perf_counter() - t0
        prof[h] = (x, np.asarray(res.Q, float))
    return TierOutput(f"simplified-1D {nx}", "simplified", {"nx": nx}, wall, prof)


def tier_analytic(p: Problem, kind: str, nx: int = 400) -> TierOutput:
    from continuum.analytic import diffusion_solution, drift_solution

    x = centres(nx, p.Lx)
    prof, wall = {}, 0.0
    for h in p.heights:
        W = float(p.W(np.array([h]))[0])
        t0 = time.perf_counter()
        parts = []
        for fn in ((drift_solution,) if kind == "drift" else (diffusion_solution,) if kind == "diffusion"
                   else (drift_solution, diffusion_solution)):
            parts.append(np.asarray(fn(x, np.asarray(p.t, float), W=W, C_liq=p.C, V=p.V, Q0=p.Q0,
                                       convention=p.convention), float))     # (nt, nx), all times at once
        Q = parts[0] if len(parts) == 1 else parts[0] + parts[1] - p.Q0   # additive split (docs/model.md §2)
        wall += time.perf_counter() - t0
        prof[h] = (x, Q)
    return TierOutput(f"analytic {kind}", "analytic", {"kind": kind, "nx": nx}, wall, prof)


# ---------------------------------------------------------------------------------------
def errors_against(tier_prof: dict, ref_prof: dict, heights, ref_baseline: dict, tier_baseline: dict,
                   x_bulk: float = np.inf) -> dict:
    """Max over heights of the x_c, phi and profile errors of a tier vs a reference.

    *_baseline: height -> (Q0_z, eps_z) of the features (4.1, 4.2) of each side (eps > 0 for
    DEM data, docs/model.md eq. (4.1)); the profile error is divided by the reference's Q0_z."""
    errs = {q: [] for q in QUANTITIES}
    for h in heights:
        (xt, Qt), (xr, Qr) = tier_prof[h], ref_prof[h]
        q0, eps = ref_baseline[h]
        xc_t, ph_t = features(xt, Qt, *tier_baseline[h])
        xc_r, ph_r = features(xr, Qr, q0, eps)
        errs["x_c"].append(mean_relative_error(xc_t, xc_r))
        errs["phi"].append(mean_relative_error(ph_t, ph_r))
        b = xr <= x_bulk if (xr <= x_bulk).sum() >= 2 else np.ones_like(xr, bool)
        errs["profile"].append(float(np.sqrt(np.mean((np.interp(xr[b], xt, Qt[-1]) - Qr[-1][b]) ** 2)) / q0))
    return {q: (float(np.max(v)) if np.all(np.isfinite(v)) else float("nan")) for q, v in errs.items()}


def problem_from_run(run: Path, dem=None, cal=None) -> Problem:
    from workflow.analysis.inputs import load
    from workflow.analysis.continuum_runs import load_calibration

    dem = dem or load(run)
    cal = cal or load_calibration(run)
    rows = nearest_rows(dem.z, default_heights(dem.H))
    heights = [float(dem.z[r]) for r in rows]
    demd = {}
    for h, r in zip(heights, rows):
        q0, eps = row_baseline(dem.x, dem.Q[0, r], dem.Lx)
        demd[h] = {"x": dem.x, "Q": dem.Q[1:, r, :], "Q0": q0, "eps": eps}
    law = cal.setup.law or "paper"
    n_of_z = None
    from continuum import laws

    if laws.get(law).needs:
        from workflow.analysis.continuum_runs import calibrated_setup

        st = calibrated_setup(dem, cal, run)
        n_of_z = (np.asarray(st.z, float), np.asarray(st.law_data["n_rows"], float))
    return Problem(C=cal.C_liq, V=dem.V, Q0=dem.Q0, Lx=dem.Lx, H=dem.H, W_top=dem.W_top,
                   H_fit=dem.H_fit, alpha=dem.alpha, W_min=cal.setup.W_min, convention=cal.setup.convention,
                   heights=heights, t=dem.t[1:], dem=demd, z_rows=np.asarray(cal.z_rows, float),
                   W_rows=np.asarray(cal.W_rows, float), law=law, law_params=dict(cal.setup.law_params or {}),
                   n_of_z=n_of_z)


def default_tiers(p: Problem, quick: bool, max_paper_steps: int):
    """(callable, description) pairs, cheapest families first; the reference is the last fast tier."""
    tiers = [(lambda: tier_analytic(p, "drift"), "analytic drift"),
             (lambda: tier_analytic(p, "diffusion"), "analytic diffusion"),
             (lambda: tier_analytic(p, "drift+diffusion"), "analytic drift+diffusion"),
             (lambda: tier_simplified(p, 100), "simplified 100"),
             (lambda: tier_simplified(p, 400), "simplified 400")]
    grids_fast = [(25, 8), (50, 16), (100, 32)] if quick else [(50, 12), (100, 25), (200, 50), (400, 100)]
    grids_paper = [(25, 8)] if quick else [(50, 12), (100, 25)]
    skipped = []
    for nx, nz in grids_paper:
        dx = p.Lx / nx
        dt_cfl = 0.5 * dx * dx / (p.C * p.gdot_max(centres(nz, p.H)))     # CFL 0.5 (appendix C)
        for dt in (dt_cfl, dt_cfl / 2):
            steps = int(math.ceil(p.t[-1] / dt))
            if steps > max_paper_steps:
                skipped.append({"tier": f"full-2D paper {nx}x{nz} dt={dt:.3g}",
                                "reason": f"needs {steps} steps > max_paper_steps={max_paper_steps}"})
                continue
            tiers.append((lambda nx=nx, nz=nz, dt=dt: tier_full(p, nx, nz, "paper", dt=dt),
                          f"paper {nx}x{nz} {dt:g}"))
    for nx, nz in grids_fast:
        tiers.append((lambda nx=nx, nz=nz: tier_full(p, nx, nz, "fast"), f"fast {nx}x{nz}"))
    return tiers, skipped


def dem_tier(run: Path, p: Problem) -> dict | None:
    """The DEM run itself as a tier: its cost (complete.json) or None when it has none."""
    from workflow.records import CompletionRecord

    c = layout.dem_complete(run)
    if not c.exists():
        return None
    comp = CompletionRecord.from_json(c)
    return {"wall_s": comp.wall_time_s, "particles": comp.atoms}


def other_dem_profiles(p: Problem, main_scales, other_run: Path):
    """Profiles of another DEM run (e.g. the same scene at another L_y) at the heights and times
    of ``p`` (in the main run's units; linear in t and z) and its feature baselines."""
    from workflow.analysis.inputs import load

    o = load(other_run)
    t_o = main_scales.time_to_nd(o.scales.time_to_si(o.t))
    if t_o[-1] < p.t[-1] * 0.999:
        raise UserError(f"--dem-runs {other_run}: its DEM ends at t = {t_o[-1]:.3g}, before the study's "
                        f"{p.t[-1]:.3g} (non-dimensional, the main run's units); rerun it longer or drop it")
    x_o = main_scales.length_to_nd(o.scales.length_to_si(o.x))
    z_o = main_scales.length_to_nd(o.scales.length_to_si(o.z))
    It = interp_matrix(t_o, p.t)
    Iz = interp_matrix(z_o, np.asarray(p.heights, float))
    prof, base = {}, {}
    for i, h in enumerate(p.heights):
        rows = np.einsum("j,tjx->tx", Iz[i], o.Q)               # (nt_o, nx_o) at height h
        prof[h] = (x_o, It @ rows)
        base[h] = row_baseline(x_o, rows[0], main_scales.length_to_nd(o.scales.length_to_si(o.Lx)))
    return prof, base, o


def run_study(run: Path, *, quick: bool = False, max_paper_steps: int = 40000, dem=None, cal=None,
              dem_runs=()) -> dict:
    """Run every tier, score it and return the study.json content.  ``dem_runs``: further DEM
    runs of the scene at other sizes, scored as tiers against this run's DEM and the reference."""
    from workflow.analysis.inputs import load

    dem = dem or load(run)
    p = problem_from_run(run, dem=dem, cal=cal)
    tiers, skipped = default_tiers(p, quick, max_paper_steps)
    outputs = [fn() for fn, _ in tiers]
    ref = outputs[-1]                                   # finest fast full-2D grid
    dem_prof = {h: (d["x"], d["Q"]) for h, d in p.dem.items()}
    base_ref = {h: (p.Q0, 0.0) for h in p.heights}
    base_dem = {h: (d["Q0"], d["eps"]) for h, d in p.dem.items()}
    xb = p.Lx - WALL_MARGIN                             # profile errors over the bulk, away from the wall
    rows = []
    for o in outputs:
        e_ref = errors_against(o.profiles, ref.profiles, p.heights, base_ref, base_ref, xb)
        e_dem = errors_against(o.profiles, dem_prof, p.heights, base_dem, base_ref, xb)
        rows.append({"tier": o.name, "family": o.family, "params": o.params, "wall_s": o.wall_s,
                     "error_ref": e_ref, "error_dem": e_dem, "info": o.info,
                     "is_reference": o is ref})
    d = dem_tier(run, p)
    if d is not None:
        e_ref = errors_against(dem_prof, ref.profiles, p.heights, base_ref, base_dem, xb)
        rows.append({"tier": "DEM (this run)", "family": "dem", "params": {"particles": d["particles"]},
                     "wall_s": d["wall_s"], "error_ref": e_ref,
                     "error_dem": {q: 0.0 for q in QUANTITIES}, "info": {}, "is_reference": False})
    for other in dem_runs:
        prof_o, base_o, o = other_dem_profiles(p, dem.scales, Path(other))
        d = dem_tier(Path(other), p) or {"wall_s": float("nan"), "particles": None}
        rows.append({"tier": f"DEM {Path(other).name}", "family": "dem",
                     "params": {"particles": d["particles"], "L": o.Lx * 2, "run": str(other)},
                     "wall_s": d["wall_s"],
                     "error_ref": errors_against(prof_o, ref.profiles, p.heights, base_ref, base_o, xb),
                     "error_dem": errors_against(prof_o, dem_prof, p.heights, base_dem, base_o, xb),
                     "info": {}, "is_reference": False})
    n_dem = 1 + len(dem_runs)
    return {"run": str(run), "C_liq": p.C, "heights": p.heights, "t": p.t.tolist(), "quick": quick,
            "reference": ref.name, "quantities": list(QUANTITIES), "tiers": rows, "skipped": skipped,
            "dem_sizes_note": (f"{n_dem} DEM sizes: this run and " + ", ".join(Path(r).name for r in dem_runs))
                              if dem_runs else "one DEM size (this run); give further runs of the scene at "
                              "other sizes with --dem-runs",
            "error_definitions": "max over heights; x_c, phi: mean relative error over DEM snapshot "
                                 "times t > 0; profile: RMS(Q - Q_ref)/Q0 at the last time"}
