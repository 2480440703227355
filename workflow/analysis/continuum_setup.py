# SPDX-License-Identifier: GPL-2.0-or-later
"""The continuum problem of one DEM run, and its solution at C_liq = 1 for every C.

- ContinuumSetup, build_setup: the non-dimensional half cell of a DEM run (workflow.analysis.
  inputs.DemData) with gdot of docs/model.md eq. (2.2) and W(z) of (2.1), and its initial field;
- solve_setup: the full model of the set-up's transport law (continuum.laws; the paper's (3.1)
  by default) on it (continuum.solvers.solve_full);
- ScaledSolution, scaled_time_grid: Q(t; C) = Q(C t; 1) for the time-independent gdot and a law
  that declares it (TransportLaw.scales_with_C: require_scaling), so one solve at C = 1 on a grid
  of scaled times s = C t serves every C (linear in s);
- observation_mask: the DEM rows every fit compares (1 d_p from the plate and the surface).

Shared by the calibration (workflow.analysis.calibrate), its estimators
(workflow.analysis.estimators) and the variants, all of which import it downwards.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum import laws
from continuum.grid import bulk_rows, centres, regrid
from continuum.profiles import W_MIN, band_width, shear_rate
from continuum.solvers import solve_full
from workflow.analysis.cell_problem import CellProblem
from workflow.analysis.compare import SURFACE_MARGIN
from workflow.records import SetupRecord
from workflow.errors import UserError


# ---------------------------------------------------------------------------------------
# the continuum set-up derived from a DEM run
@dataclass(kw_only=True)
class ContinuumSetup(CellProblem):
    """Non-dimensional continuum problem on the half cell matching one DEM run."""

    x: np.ndarray          # (nx,) cell centres in [0, Lx]
    z: np.ndarray          # (nz,) cell centres in [0, H]
    gdot: np.ndarray       # (nz, nx) shear rate (docs/model.md eq. (2.2) with W(z) of (2.1))
    Q_init: np.ndarray     # (nz, nx) initial liquid content
    initial: str
    profile: str = "fit21"
    W_rows: np.ndarray | None = None
    law_data: dict | None = None                        # the law's measured data (e.g. n_rows)

    def law_data_1d(self, z: float) -> dict | None:
        """The law's data at one height (the simplified model): n(z) interpolated in the rows."""
        if self.law_data and "n_rows" in self.law_data:
            return {"n": float(np.interp(z, self.z, np.asarray(self.law_data["n_rows"], float)))}
        return None

    def W_at(self, z) -> np.ndarray:
        """Band width at heights z (linear in the rows)."""
        return np.interp(np.asarray(z, float), self.z, self.W_rows)

    @property
    def nx(self) -> int:
        return self.x.size

    @property
    def nz(self) -> int:
        return self.z.size

    def record(self) -> SetupRecord:
        """The settings that rebuild this set-up from the same DEM run (calibration.json "setup")."""
        other = self.law != laws.DEFAULT         # the default law's records stay as they were
        problem = {k: getattr(self, k) for k in CellProblem.problem_fields()}
        problem.update(law=self.law if other else None, law_params=dict(self.law_params) if other else None)
        return SetupRecord(nx=self.nx, nz=self.nz, initial=self.initial, profile=self.profile, **problem)


def band_rows(dem, z, W_min: float, profile: str = "auto") -> tuple[np.ndarray, str]:
    """W on the rows z: (2.1) with the fitted parameters ("fit21"), the erf fits W(z) of the CG
    interpolated ("measured"), or "auto" (fit21 when the (2.1) fit is sane, else measured)."""
    if profile not in ("auto", "fit21", "measured"):
        raise UserError(f"profile must be auto, fit21 or measured, got {profile!r}")
    if profile == "auto":
        profile = "fit21" if dem.band_fit_ok else "measured"
    if profile == "fit21":
        W = np.asarray(band_width(np.asarray(z) - dem.z0, W_top=dem.W_top, H=dem.H_fit, alpha=dem.alpha,
                                  W_min=W_min), float)
    else:
        if dem.W_z.size < 2:
            raise UserError("profile 'measured' needs the W(z) list of fit.json")
        W = np.maximum(np.interp(z, dem.W_zz, dem.W_z), W_min)
    return W, profile


def build_setup(dem, *, nx: int = 120, nz: int = 48, W_min: float = W_MIN, convention: str = "erf",
                initial: str = "dem", profile: str = "auto", law: str = laws.DEFAULT, law_params=None,
                law_data=None) -> ContinuumSetup:
    """Continuum problem for ``dem`` (a workflow.analysis.inputs.DemData).

    gdot(x, z): (2.2) with W(z) of the fitted (2.1) (W_top, H_fit, alpha), floored at W_min
    (default continuum.profiles.W_MIN, docs/model.md eq. (2.1)).
    convention "erf" (default) is the derivative of the erf profile the CG fit uses for v_y,
    so gdot is the DEM's own shear rate; "paper" is the paper's prefactor (docs/model.md eq. (2.2)).
    initial "dem": Q_init is the DEM initial state regridded (its wall and surface structure
    is then carried by both models alike); "uniform": Q0 everywhere (the paper's choice).
    law, law_params, law_data: the transport law (continuum.laws) and its parameters besides
    C_liq (checked against the law's ranges: UserError naming the parameter) and data.
    """
    try:
        lw = laws.get(law)
        law_params = laws.parse_params(lw, [f"{k}={v}" for k, v in dict(law_params or {}).items()])
        if lw.needs:
            lw.data_check(law_data)
    except laws.LawError as exc:
        raise UserError(str(exc)) from None
    if nx < 4 or nz < 2:
        raise UserError(f"continuum grid {nx} x {nz} too small (need nx >= 4, nz >= 2)")
    if initial not in ("dem", "uniform"):
        raise UserError(f"initial must be 'dem' or 'uniform', got {initial!r}")
    x = centres(nx, dem.Lx)
    z = centres(nz, dem.H)
    W, profile = band_rows(dem, z, W_min, profile)
    gdot = np.asarray(shear_rate(x[None, :], W[:, None], V=dem.V, convention=convention), float)
    if initial == "dem":
        Q_init = regrid(dem.Q[0], dem.x, dem.z, x, z)
    else:
        Q_init = np.full((nz, nx), dem.Q0)
    return ContinuumSetup(x=x, z=z, gdot=gdot, Q_init=Q_init, Q0=dem.Q0, V=dem.V, Lx=dem.Lx, H=dem.H,
                          W_top=dem.W_top, H_fit=dem.H_fit, alpha=dem.alpha, W_min=W_min,
                          convention=convention, initial=initial, profile=profile, W_rows=W,
                          law=law, law_params=law_params, law_data=law_data)


def solve_setup(setup: ContinuumSetup, times, *, C_liq: float = 1.0, scheme: str = "fast", dt=None,
                rtol: float = 1e-3, clock_times: bool = False):
    """The full model (3.1) of ``setup`` at ``times`` -> continuum.solvers.ContinuumResult
    (fast scheme at relative tolerance ``rtol``: tighter than the package default, since the
    calibration differentiates the solution with respect to C_liq)."""
    return solve_full(times=np.asarray(times, float), C_liq=C_liq, nx=setup.nx, nz=setup.nz, H=setup.H,
                      gdot=setup.gdot, scheme=scheme, dt=dt, Q_init=setup.Q_init, law_data=setup.law_data,
                      clock_times=clock_times, **setup.solve_kwargs(), **({"rtol": rtol} if scheme == "fast" else {}))


def law_clock(setup: ContinuumSetup):
    """clock(C, t) of the set-up's law when its mobility changes with time, else None (C t)."""
    lw = laws.get(setup.law)
    if not lw.time_dependent:
        return None
    p = lw.params(**setup.law_params)
    return lambda C, t: lw.clock(lw.with_C(p, C), t, setup.law_data)


def require_scaling(setup: ContinuumSetup, what: str) -> None:
    """UserError unless the set-up's law scales with C (Q(t; C) = Q(C t; 1), ScaledSolution)."""
    if not laws.get(setup.law).scales_with_C:
        raise UserError(f"law {setup.law}: its solution does not scale with C_liq, and {what} solves once at "
                        "C = 1 for every C; choose a law that scales (continuum.laws)")


# ---------------------------------------------------------------------------------------
# Q(t; C) = Q(C t; 1)
@dataclass
class ScaledSolution:
    """Solution at C_liq = 1 on scaled times s (ascending, s[0] = 0); fields (ns, ...)."""

    s: np.ndarray
    F: np.ndarray

    def at(self, s_query) -> np.ndarray:
        """Fields at scaled times s_query (linear in s); raises beyond the solved range."""
        s_query = np.atleast_1d(np.asarray(s_query, float))
        if s_query.max() > self.s[-1] * (1 + 1e-12):
            raise ValueError(f"scaled time {s_query.max():g} beyond the solved range {self.s[-1]:g}")
        j = np.clip(np.searchsorted(self.s, s_query) - 1, 0, self.s.size - 2)
        w = (s_query - self.s[j]) / (self.s[j + 1] - self.s[j])
        w = w.reshape((-1,) + (1,) * (self.F.ndim - 1))
        return (1 - w) * self.F[j] + w * self.F[j + 1]


#: the unit solution's time grid reaches these factors below the smallest and above the largest C t
TIME_GRID_MARGINS = (0.999, 1.001)


def scaled_time_grid(t_data, c_lo: float, c_hi: float, n: int = 320, clock=None) -> np.ndarray:
    """s = 0 plus n geometric points covering C t for C in [c_lo, c_hi] and every data time
    (``clock(C, t)``: a time-dependent law's clock instead of C t, continuum.laws.base)."""
    tpos = np.asarray(t_data, float)
    tpos = tpos[tpos > 0]
    if clock is not None:
        return np.concatenate([[0.0], np.geomspace(float(clock(c_lo, tpos.min())) * TIME_GRID_MARGINS[0],
                                                  float(clock(c_hi, tpos.max())) * TIME_GRID_MARGINS[1], n)])
    return np.concatenate([[0.0], np.geomspace(c_lo * tpos.min() * TIME_GRID_MARGINS[0],
                                              c_hi * tpos.max() * TIME_GRID_MARGINS[1], n)])


def observation_mask(dem, margin: float = SURFACE_MARGIN) -> np.ndarray:
    """Rows of the DEM grid used in the fit: ``margin`` (d_p) away from the plate and the surface."""
    rows = bulk_rows(dem.z, dem.H, margin)
    if rows.sum() < 2:
        rows = np.ones_like(dem.z, bool)
    return rows
