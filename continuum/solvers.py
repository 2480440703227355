# SPDX-License-Identifier: GPL-2.0-or-later
"""Finite-volume solvers of the full model (3.1) and the simplified model (5.1).

Non-dimensional units (docs/model.md §2): lengths in d_p, time in 1/gdot_c^s.
Half cell x in [0, Lx] (no flux at x = 0 by symmetry and at the wall), z in [0, H]; cell
centres x_i = (i + 1/2) dx, z_k = (k + 1/2) dz.  Q arrays are (nz, nx) (full) or (nx,).
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from continuum import grid as fv
from continuum import laws
from continuum import profiles as pr
from continuum.schemes import (SplitOperator, theta_integrate, theta_integrate_sparse, trbdf2_integrate,
                               tridiagonals)

SCHEMES = ("fast", "paper")
PAPER_DT = 1e-4
#: fewest cells per band width W before a run warns that the band is under-resolved
MIN_CELLS_PER_W = 4.0


class ContinuumWarning(UserWarning):
    """A run that completes but whose result should not be trusted as is."""


@dataclass
class ContinuumResult:
    """Result of one continuum run (non-dimensional units)."""
    x: np.ndarray            # (nx,) cell centres
    z: np.ndarray | None     # (nz,) cell centres, None for the simplified model
    t: np.ndarray            # (nt,) requested times
    Q: np.ndarray            # (nt, nz, nx) or (nt, nx)
    mass: np.ndarray         # (nt,) int Q dx (dz)
    wall_s: float
    scheme: str
    info: dict = field(default_factory=dict)
    gdot: np.ndarray | None = None   # shear rate used, on the cell centres
    W: np.ndarray | float | None = None  # band width(s) used (None if gdot was given)


def _check_times(times) -> np.ndarray:
    t = np.atleast_1d(np.asarray(times, dtype=float))
    if t.ndim != 1 or t.size == 0:
        raise ValueError("times: give at least one output time")
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ValueError(f"times must be finite and >= 0, got {t.tolist()}")
    if np.any(np.diff(t) <= 0):
        raise ValueError(f"times must be strictly increasing, got {t.tolist()}")
    return t


def _check_positive(name, value):
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


def _check_size(name, value):
    if int(value) != value or value < 2:
        raise ValueError(f"{name} must be an integer >= 2, got {value}")
    return int(value)


def _initial(Q_init, Q0, shape):
    if not (np.isfinite(Q0) and Q0 >= 0):
        raise ValueError(f"Q0 must be >= 0 and finite, got {Q0}")
    if Q_init is None:
        return np.full(shape, float(Q0))
    q = np.asarray(Q_init, dtype=float)
    if q.shape != shape:
        raise ValueError(f"Q_init has shape {q.shape}, expected {shape}")
    if not np.all(np.isfinite(q)) or np.any(q < 0):
        raise ValueError("Q_init must be finite and >= 0")
    return q.copy()


def _check_gdot(gdot, shape):
    g = np.asarray(gdot, dtype=float)
    if g.shape != shape:
        raise ValueError(f"gdot has shape {g.shape}, expected {shape} (cell centres)")
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValueError("gdot must be finite and >= 0")
    return g


def _resolution_warnings(W, dx, Lx) -> list:
    msgs = []
    W = np.atleast_1d(W)
    if W.size and W.min() / dx < MIN_CELLS_PER_W:
        msgs.append(f"band width W={W.min():.3g} is resolved by only {W.min() / dx:.2g} cells "
                    f"(dx={dx:.3g}; want >= {MIN_CELLS_PER_W:g}): x_c and phi are under-resolved")
    if W.size and Lx < 3.0 * W.max():
        msgs.append(f"half width Lx={Lx:g} < 3 W (W={W.max():.3g}): the wall truncates the shear band")
    return msgs


def _law(law, C_liq, law_params):
    """(law instance, its Params at C_liq): C_liq is checked by the solver, the others by the law."""
    lw = laws.get(law) if isinstance(law, str) else law
    return lw, lw.with_C(lw.params(**dict(law_params or {})), C_liq)


def _clocked(lw, lp, t, clock_times=False, data=None):
    """(times to integrate, Params to integrate with): a time-dependent law integrates its C = 1
    operator on its clock (continuum.laws.base; ``clock_times``: t are clock times already, the
    unit solution); every other law its own at t."""
    if not lw.time_dependent:
        return t, lp
    if clock_times:
        return t, lw.with_C(lp, 1.0)
    tau = np.asarray(lw.clock(lp, t, data), float)
    if np.any(np.diff(tau) <= 0):
        raise ValueError(f"law {lw.name}: its clock does not increase over the output times")
    return tau, lw.with_C(lp, 1.0)


def _law_info(info, lw, p):
    if lw.name != laws.DEFAULT:      # the default law's records stay as they were
        info.update(law=lw.name, law_params=lw.shape(p))


def _run(M, split_parts, q0, t, scheme, dt, f, on_violation, rtol, C_liq, g, dx, dz, cfl=pr.cfl_number):
    info = {}
    gmax = float(g.max()) if g.size else 0.0
    if scheme == "paper":
        dt = PAPER_DT if dt is None else dt
        _check_positive("dt", dt)
        if split_parts is None:  # unsplit theta scheme on the whole operator
            Q, it = theta_integrate_sparse(M, q0, t, dt, f=f, on_violation=on_violation)
            info.update(theta_f=f, dt=dt, dimension_split=False)
        else:
            Q, it = theta_integrate(SplitOperator(split_parts), q0, t, dt, f=f, on_violation=on_violation)
            info.update(theta_f=f, dt=dt, dimension_split=len(split_parts) > 1)
    elif scheme == "fast":
        if dt is not None:
            _check_positive("dt", dt)
        Q, it = trbdf2_integrate(M, q0, t, rtol=rtol, h_init=dt)
        dt = it.extra.get("h0", dt or 0.0)
        info.update(rtol=rtol, dt_first=dt)
    else:
        raise ValueError(f"unknown scheme {scheme!r} (choose from {', '.join(SCHEMES)})")
    info.update(steps=it.steps, substeps=it.substeps, rejected=it.rejected,
                factorisations=it.factorisations, warnings=list(it.warnings), **it.extra)
    info["gdot_max"] = gmax
    info["cfl_x"] = cfl(C_liq, gmax, dt, dx)
    if dz is not None:
        info["cfl_z"] = cfl(C_liq, gmax, dt, dz)
    info["cfl"] = max(info["cfl_x"], info.get("cfl_z", 0.0))
    if "h_max" in info:  # fast scheme: CFL of its largest step as well
        info["cfl_largest_step"] = cfl(C_liq, gmax, info["h_max"], min(dx, dz or dx))
    return Q, info


def _emit(info, extra_msgs):
    info["warnings"] = list(extra_msgs) + info["warnings"]
    for msg in info["warnings"]:
        warnings.warn(msg, ContinuumWarning, stacklevel=3)


def solve_full(*, times, C_liq=pr.C_LIQ, Q0=pr.Q0_PAPER, nx=400, nz=100, Lx=pr.HALF_WIDTH,
               H=pr.H_FILL, gdot=None, scheme="fast", dt=None, V=pr.V_PAPER, W_top=pr.W_TOP,
               alpha=pr.ALPHA, W_min=pr.W_MIN, convention="paper", Q_init=None,
               f=0.5, on_violation="substep", rtol=3e-2, split=True, law="paper", law_params=None,
               law_data=None, clock_times=False) -> ContinuumResult:
    """Full model dQ/dt = C_liq lap(gdot Q) (3.1) on [0, Lx] x [0, H], no flux everywhere, or the
    transport law ``law`` (a name of continuum.laws.LAWS or a law) with its parameters besides
    C_liq in ``law_params`` ({name: value}, checked against the law's ranges) and its measured
    data in ``law_data``.  A law whose mobility changes with time integrates its C = 1 operator on
    its clock (``clock_times=True``: ``times`` are clock times, and the result the unit solution).

    scheme "fast" (adaptive TR-BDF2, dt = first step) or "paper" (theta scheme, weight f,
    dt default 1e-4; split=True: dimension-split tridiagonal sweeps x then z, order
    alternated every step; split=False: unsplit, one sparse LU).  on_violation: "substep" or
    "refuse" when the theta scheme's positivity condition fails.  gdot: optional (nz, nx) array on
    the cell centres (else (2.2) with W(z) of (2.1)).  Q_init: optional (nz, nx), default Q0.
    """
    t = _check_times(times)
    nx, nz = _check_size("nx", nx), _check_size("nz", nz)
    for name, v in (("C_liq", C_liq), ("Lx", Lx), ("H", H)):
        _check_positive(name, v)
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r} (choose from {', '.join(SCHEMES)})")
    gx, gz = fv.Grid1D(nx, Lx), fv.Grid1D(nz, H)
    x, z = gx.centres, gz.centres
    W = None
    if gdot is None:
        for name, v in (("V", V), ("W_top", W_top), ("W_min", W_min)):
            _check_positive(name, v)
        W = pr.band_width(z, W_top, H, alpha, W_min)
        g = pr.shear_rate(x[None, :], W[:, None], V, convention)
        msgs = _resolution_warnings(W, gx.h, Lx)
    else:
        g = _check_gdot(gdot, (nz, nx))
        msgs = []
    lw, lp = _law(law, C_liq, law_params)
    q0 = _initial(Q_init, Q0, (nz, nx))
    fixed = lw.fixed_part(lp, q0)          # liquid the law never moves (continuum.laws.base)
    if fixed is not None:
        q0 = q0 - fixed
    t0 = time.perf_counter()
    ts, ls = _clocked(lw, lp, t, clock_times, law_data)
    M, parts = None, None
    if scheme == "paper" and split:
        parts = lw.split_2d(ls, g, gz.h, gx.h, law_data)
    if parts is None:
        M = lw.matrix_2d(ls, g, gz.h, gx.h, law_data)
    Q, info = _run(M, parts, q0, ts, scheme, dt, f, on_violation, rtol, ls.C_liq, g, gx.h, gz.h,
                   cfl=lambda c, gm, d, h: lw.cfl(ls, gm, d, h))
    wall = time.perf_counter() - t0
    Q = Q.reshape(t.size, nz, nx)
    if fixed is not None:
        Q = Q + fixed[None]
    _law_info(info, lw, lp)
    info.update(model="full", nx=nx, nz=nz, dx=gx.h, dz=gz.h, Lx=Lx, H=H, C_liq=C_liq, Q0=Q0,
                convention=convention if gdot is None else "given")
    _emit(info, msgs)
    mass = Q.sum(axis=(1, 2)) * gx.h * gz.h
    return ContinuumResult(x=x, z=z, t=t, Q=Q, mass=mass, wall_s=wall, scheme=scheme, info=info,
                           gdot=g, W=W)


def solve_simplified(*, times, W=None, gdot=None, C_liq=pr.C_LIQ, Q0=pr.Q0_PAPER, nx=400,
                     Lx=pr.HALF_WIDTH, scheme="fast", dt=None, V=pr.V_PAPER, convention="paper",
                     Q_init=None, f=0.5, on_violation="substep", rtol=3e-2, law="paper", law_params=None,
                     law_data=None) -> ContinuumResult:
    """Simplified model dQ/dt = C_liq d2(gdot Q)/dx2 (5.1) at one height (band width W), or the
    transport law ``law`` at that height (see solve_full).

    Give W (then gdot is (2.2)) or gdot as an (nx,) array on the cell centres.
    """
    t = _check_times(times)
    nx = _check_size("nx", nx)
    for name, v in (("C_liq", C_liq), ("Lx", Lx)):
        _check_positive(name, v)
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r} (choose from {', '.join(SCHEMES)})")
    gx = fv.Grid1D(nx, Lx)
    x = gx.centres
    if gdot is None:
        if W is None:
            raise ValueError("solve_simplified needs W (band width) or a gdot array")
        _check_positive("W", W)
        _check_positive("V", V)
        g = pr.shear_rate(x, W, V, convention)
        msgs = _resolution_warnings(W, gx.h, Lx)
    else:
        g = _check_gdot(gdot, (nx,))
        msgs = []
    lw, lp = _law(law, C_liq, law_params)
    q0 = _initial(Q_init, Q0, (nx,))
    fixed = lw.fixed_part(lp, q0)
    if fixed is not None:
        q0 = q0 - fixed
    t0 = time.perf_counter()
    ts, ls = _clocked(lw, lp, t, data=law_data)
    M = lw.matrix_1d(ls, g, gx.h, law_data)
    parts = [(*tridiagonals(M), None)] if scheme == "paper" else None
    Q, info = _run(M, parts, q0, ts, scheme, dt, f, on_violation, rtol, ls.C_liq, g, gx.h, None,
                   cfl=lambda c, gm, d, h: lw.cfl(ls, gm, d, h))
    wall = time.perf_counter() - t0
    if fixed is not None:
        Q = Q + fixed[None]
    _law_info(info, lw, lp)
    info.update(model="simplified", nx=nx, dx=gx.h, Lx=Lx, C_liq=C_liq, Q0=Q0,
                convention=convention if gdot is None else "given")
    _emit(info, msgs)
    mass = Q.sum(axis=1) * gx.h
    return ContinuumResult(x=x, z=None, t=t, Q=Q, mass=mass, wall_s=wall, scheme=scheme, info=info,
                           gdot=g, W=W)
