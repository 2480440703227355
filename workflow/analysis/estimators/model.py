# SPDX-License-Identifier: GPL-2.0-or-later
"""The continuum prediction every model-based estimator (field, drain, xc) compares with the DEM.

Like with like (issue: the DEM field is a coarse graining): the continuum Q(x, z, t) of the
full model (3.1) is

1. coarse-grained with the CG's own kernel (coarse_grain.smoothing: Gaussian of the run's
   width w in x and z, cut at 3 w, mirrored at the edges of the CG grid - the bottom of the
   glued layer under the plate, the side walls' glued layers, 3 d_p above the surface -
   exactly as `wetshear cg` deposits particles, the half cell deposited at +-x and folded as
   the DEM field is), and
2. averaged over the snapshots of each CG time window (their dump times since the start of
   shearing, from run.json ``dump_steps``), before any residual is taken.

The initial DEM window has already been coarse-grained once (the continuum starts from it), so
the prediction of window k is Q_DEM(window 0) + S[<Q(t)>_k - <Q(t)>_0]: the DEM initial field
plus the coarse-grained, window-averaged change of the continuum (S the kernel).  It equals
the DEM at window 0 exactly, and the structure the continuum develops (the peak, the drained
band centre) is blurred as the CG blurs the DEM's.  Without the kernel (``smooth=False``, the
old comparison) the prediction is the continuum field bilinearly regridded on the CG points
at the window centre times.

Q(t; C) = Q(C t; 1) for the time-independent gdot and a law that declares it
(continuum.laws: TransportLaw.scales_with_C; build_context refuses another), so one solve at
C = 1 on a grid of scaled times s serves every C (linear interpolation in s, workflow.analysis.continuum_setup.ScaledSolution);
the kernel and the fold are linear and are applied once to that unit solution.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from coarse_grain.smoothing import Axis, apply, axis_matrix, half_cell_x_matrix, window_groups
from continuum.grid import bulk_rows, interp_matrix, nearest
from workflow.analysis.continuum_setup import (ScaledSolution, law_clock, require_scaling, scaled_time_grid,
                                               solve_setup)
from workflow.analysis.estimators.result import C_RANGE_DEFAULT
from workflow import layout
from workflow.errors import UserError
from workflow.records import RunRecord



@dataclass(frozen=True)
class CGKernel:
    """The kernel and grid of cg/fields.h5 in non-dimensional units (lengths / d_p)."""

    width: float
    cut: float
    wall: str
    x: Axis
    z: Axis
    x_mid: float
    half: bool
    window: int


KERNEL_ATTRS = ("kernel_width", "kernel_cut", "wall_treatment", "x_lo", "x_hi", "nx", "z_lo", "z_hi", "nz")


def read_kernel(dem) -> CGKernel | None:
    """The CG kernel recorded in the attributes of ``dem``'s fields.h5; None if it records none
    (a field written by hand, not by `wetshear cg`)."""
    import h5py

    path = dem.paths["cg"]
    with h5py.File(path, "r") as f:
        a = dict(f.attrs)
    if any(k not in a for k in KERNEL_ATTRS):
        return None
    L = dem.scales.length_to_nd
    try:
        return CGKernel(width=L(float(a["kernel_width"])), cut=float(a["kernel_cut"]), wall=str(a["wall_treatment"]),
                        x=Axis(L(float(a["x_lo"])), L(float(a["x_hi"])), int(a["nx"]),
                               bool(a.get("periodic_x", False))),
                        z=Axis(L(float(a["z_lo"])), L(float(a["z_hi"])), int(a["nz"]),
                               bool(a.get("periodic_z", False))),
                        x_mid=L(float(a.get("x_mid", 0.0))), half=bool(a.get("half", False)),
                        window=int(a.get("window", 1)))
    except (TypeError, ValueError) as exc:
        raise UserError(f"{path}: unreadable kernel attributes ({exc})") from None


def window_subtimes(dem, run_json: RunRecord | None, kernel: CGKernel | None) -> tuple[list[np.ndarray], str]:
    """Times since the start of shearing (non-dimensional, >= 0) of the dumps in each kept CG
    window of ``dem`` (window 0 = the initial state), and how they were found.

    From run.json ``dump_steps`` x ``dt`` in the groups coarse_grain.pipeline averaged
    (workflow.analysis.windows.window_groups, the one builder, which checks them against the
    fields' windows and raises where they disagree).  Without a run (fields given directly, no
    run.json) or a recorded kernel every window is its centre time alone (dem.t); a run.json
    without its dump steps or time step is a UserError, not a silent fallback."""
    from workflow.analysis.windows import window_groups as dump_groups

    if run_json is None or kernel is None:
        return [np.array([t]) for t in dem.t], "window centre times (no dump list to average over)"
    steps, dt = run_json.dump_steps, run_json.dt
    if not steps or dt is None:
        raise UserError(f"{dem.paths['cg']}: the run's run.json has no "
                        f"{'dump_steps' if not steps else 'dt'}: the dumps each CG window averaged are unknown")
    steps = np.sort(np.asarray(steps, float))
    wg = dump_groups(dem, steps.size, steps)
    t_shear = float(dem.raw["t_shear_s"])
    out = [np.maximum(dem.scales.time_to_nd(steps[wg.groups[k]] * dt - t_shear), 0.0) for k in wg.keep]
    return out, f"the {wg.window} dump times of each CG window (run.json dump_steps)"


class ForwardModel:
    """Predictions Q(window; C) on the DEM grid (dem.z, dem.x) for one continuum set-up."""

    def __init__(self, dem, setup, s: np.ndarray, Q_unit: np.ndarray, kernel: CGKernel | None,
                 subtimes: list[np.ndarray], smooth: bool):
        self.dem, self.setup, self.smooth = dem, setup, smooth
        self.clock = law_clock(setup)           # None: C t (a law whose mobility does not age)
        if smooth:
            Mz, Mx = smoothing_matrices(dem, setup, kernel)
            S = apply(Mz, Q_unit, Mx)
            times = subtimes
        else:
            S = apply(interp_matrix(setup.z, dem.z), Q_unit, interp_matrix(setup.x, dem.x))   # = regrid
            times = [np.array([t]) for t in dem.t]
        self.unit = ScaledSolution(s=s, F=S)
        self.T = np.concatenate(times)
        sizes = np.array([tt.size for tt in times])
        self._starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        self._sizes = sizes.reshape((-1, 1, 1)).astype(float)
        self._cache = {}

    def _rows(self, rows):
        key = None if rows is None else tuple(np.flatnonzero(np.asarray(rows)) if np.asarray(rows).dtype == bool
                                              else np.asarray(rows, int))
        if key not in self._cache:
            F = self.unit.F if key is None else self.unit.F[:, list(key), :]
            base = self.dem.Q[0] if key is None else self.dem.Q[0][list(key), :]
            self._cache[key] = (ScaledSolution(s=self.unit.s, F=np.ascontiguousarray(F)), base)
        return self._cache[key]

    def predict(self, C: float, rows=None) -> np.ndarray:
        """(nt, nrows, nx) predicted Q of every kept window (window 0 included) at C."""
        sol, base = self._rows(rows)
        F = sol.at(C * self.T if self.clock is None else self.clock(C, self.T))   # (K, nr, nx)
        W = np.add.reduceat(F, self._starts, axis=0) / self._sizes   # window means (no BLAS: cheap)
        if self.smooth:
            return base[None] + (W - W[:1])
        return W


def smoothing_matrices(dem, setup, kernel: CGKernel):
    """(Mz, Mx): the CG kernel from the continuum cells of ``setup`` to the DEM rows dem.z and the
    folded half-cell columns dem.x (see the module docstring)."""
    dx, dz = setup.Lx / setup.nx, setup.H / setup.nz
    cols_x = kernel.x
    if kernel.half:                 # grid over x >= x_mid: the folded points deposit on it directly
        Mx_all = axis_matrix(kernel.x_mid + setup.x, dx, cols_x, kernel.width, kernel.cut, kernel.wall)
        xh = cols_x.centres - kernel.x_mid
    else:
        xh, Mx_all = half_cell_x_matrix(setup.x, dx, cols_x, kernel.width, kernel.x_mid, kernel.cut, kernel.wall)
    Mz_all = axis_matrix(setup.z, dz, kernel.z, kernel.width, kernel.cut, kernel.wall)
    ix = _match(xh, dem.x, "x")
    iz = _match(kernel.z.centres, dem.z, "z")
    return Mz_all[iz], Mx_all[ix]


def _match(grid: np.ndarray, wanted: np.ndarray, axis: str) -> np.ndarray:
    j = np.clip(np.searchsorted(grid, wanted), 1, grid.size - 1)
    j = np.where(np.abs(grid[j - 1] - wanted) <= np.abs(grid[j] - wanted), j - 1, j)
    tol = 1e-6 * (grid[1] - grid[0]) if grid.size > 1 else 1e-9
    if np.any(np.abs(grid[j] - wanted) > max(tol, 1e-9)):
        raise UserError(f"the CG grid attributes of fields.h5 do not reproduce its {axis} centres")
    return j


def scaled_setup(setup, factor: float):
    """``setup`` with W(z) scaled by ``factor`` (then floored at W_min again) and gdot rebuilt."""
    if factor == 1.0:
        return setup
    from continuum.profiles import shear_rate

    W = np.maximum(np.asarray(setup.W_rows) * factor, setup.W_min)
    g = np.asarray(shear_rate(setup.x[None, :], W[:, None], V=setup.V, convention=setup.convention), float)
    return replace(setup, W_rows=W, gdot=g)


@dataclass
class Context:
    """What the estimators share: the DEM run, the continuum set-up, the kernel, the windows,
    and the forward models for each scale of W(z) (solved on demand, once)."""

    dem: object
    run_dir: object
    setup: object
    smooth: bool
    kernel: CGKernel | None
    subtimes: list
    subtimes_note: str
    run_json: RunRecord | None      # None: fields given without their run folder
    c_lo: float = C_RANGE_DEFAULT[0]
    c_hi: float = 1e2
    n_s: int = 320
    n_boot: int = 200
    margin: float = 1.0
    smoothing_note: str = ""
    smooth_initial: str = "level"      # continuum initial state of the smoothed comparison: "level" or "dem"
    Q0_level: float = float("nan")
    solve_wall_s: dict = field(default_factory=dict)
    solve_info: dict = field(default_factory=dict)
    _models: dict = field(default_factory=dict)

    @property
    def to_paper(self) -> float:
        """Factor from a C in the set-up's convention to the paper's (only C gdot enters)."""
        from continuum.profiles import prefactor

        return prefactor(self.setup.convention) / prefactor("paper")

    def initial_level(self) -> float:
        """The uniform liquid content whose coarse graining matches the DEM's initial window in
        the bulk (``margin`` from plate and surface, WALL_MARGIN from the side wall): the CG mean
        there is lower, since kernel mass spills over the bed's edges."""
        from workflow.analysis.compare import WALL_MARGIN

        dem = self.dem
        Mz, Mx = smoothing_matrices(dem, self.setup, self.kernel)
        S1 = apply(Mz, np.ones((self.setup.nz, self.setup.nx)), Mx)
        rows = bulk_rows(dem.z, dem.H, self.margin)
        cols = dem.x <= dem.Lx - WALL_MARGIN
        if not rows.any() or not cols.any():
            rows, cols = np.ones_like(dem.z, bool), np.ones_like(dem.x, bool)
        b = np.ix_(rows, cols)
        return float(dem.Q[0][b].mean() / S1[b].mean())

    def model(self, factor: float = 1.0) -> ForwardModel:
        if factor not in self._models:
            st = scaled_setup(self.setup, factor)
            if self.smooth and self.smooth_initial == "level":   # the unsmoothed initial state
                st = replace(st, Q_init=np.full_like(st.Q_init, self.Q0_level))
            T = np.concatenate(self.subtimes) if self.smooth else self.dem.t
            s = scaled_time_grid(np.concatenate([T, self.dem.t]), self.c_lo, self.c_hi, self.n_s, clock=law_clock(st))
            t0 = time.perf_counter()
            res = solve_setup(st, s, C_liq=1.0, scheme="fast", clock_times=True)   # the unit solution
            self.solve_wall_s[f"W*{factor:g}"] = time.perf_counter() - t0
            if factor == 1.0:
                self.solve_info = {k: v for k, v in (getattr(res, "info", {}) or {}).items()
                                   if isinstance(v, (int, float, str, bool))}
            self._models[factor] = ForwardModel(self.dem, st, s, np.asarray(res.Q), self.kernel, self.subtimes,
                                                self.smooth)
        return self._models[factor]


def build_context(dem, run_dir, setup, *, smooth: bool = True, c_lo: float = C_RANGE_DEFAULT[0], c_hi: float = C_RANGE_DEFAULT[1],
                  n_s: int = 320, n_boot: int = 200, margin: float = 1.0, smooth_initial: str = "level") -> Context:
    """The shared context; ``smooth`` needs the kernel attributes of fields.h5 (`wetshear cg`
    writes them) - without them the fields are compared unsmoothed, and the context says so.

    smooth_initial: the continuum's initial state in the smoothed comparison - "level"
    (default): uniform at Context.initial_level(), the liquid content whose coarse graining is the
    DEM's initial window in the bulk (the DEM's own initial structure stays in the prediction
    through its base, estimators.model); "dem": the setup's own (the CG initial window
    regridded, i.e. coarse-grained twice once the prediction is smoothed)."""
    if smooth_initial not in ("level", "dem"):
        raise UserError(f"smooth_initial must be 'level' or 'dem', got {smooth_initial!r}")
    require_scaling(setup, "the estimators' forward model")
    # a run's own run.json, read or refused (never silently empty: the window subtimes come from it);
    # without a run folder (fields given directly) the windows are taken at their centres
    rj = RunRecord.from_json(layout.run_json(run_dir)) if run_dir is not None else None
    kernel = read_kernel(dem)
    note = ""
    if smooth and kernel is None:
        smooth = False
        note = "fields.h5 records no CG kernel (kernel_width, grid): compared without smoothing"
    subtimes, how = window_subtimes(dem, rj, kernel) if smooth else ([np.array([t]) for t in dem.t], "")
    ctx = Context(dem=dem, run_dir=run_dir, setup=setup, smooth=smooth, kernel=kernel, subtimes=subtimes,
                  subtimes_note=how, run_json=rj, c_lo=c_lo, c_hi=c_hi, n_s=n_s, n_boot=n_boot,
                  margin=margin, smoothing_note=note, smooth_initial=smooth_initial)
    if ctx.smooth:
        ctx.Q0_level = ctx.initial_level()
    if not math.isfinite(ctx.to_paper):
        raise UserError(f"unknown convention {setup.convention!r}")
    return ctx
