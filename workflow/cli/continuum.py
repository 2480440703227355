# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear continuum`: the continuum stage of a run, or the standalone solver.

    wetshear continuum RUN     the calibrated continuum runs of a run directory or scene name
                               (continuum/calibrated.h5; needs calibrate/calibration.json)
    wetshear continuum --model full|simplified [--scheme fast|paper] [--nx --nz --dt --t-end]
                       [--W w | --z z1,z2] [--times t1,t2,...] [--out FILE.h5] [--json]
                               the full (3.1) or simplified (5.1) model on its own

Standalone: non-dimensional units (lengths in d_p, time in 1/gdot_c^s); prints features
(x_c, phi per requested time and height), as JSON with --json; --out FILE.h5 stores Q at the
requested times.  Defaults are the paper's values (continuum.profiles, docs/model.md §2).
"""
from __future__ import annotations

import math
import sys
import warnings


from continuum.grid import nearest
from continuum import profiles as pr
from continuum.solvers import PAPER_DT
from workflow.atomic import dumps
from workflow.cli.args import (ALPHA_RANGE, BAND_WIDTH_RANGE, add_convention, floats,
                               in_range, output_file, output_times, require_positive)
from workflow.analysis.cell_problem import CellProblem
from workflow.errors import UserError

#: the paper's comparison heights z = 3.6, 5.4 and final time (docs/model.md §5: x_c(t) up to t = 72)
DEFAULT_Z = tuple(f * pr.H_FILL for f in pr.COMPARISON_HEIGHT_FRACTIONS)
T_END = 72.0
#: the most fixed steps the paper scheme takes on request (the paper's own run: 720,000)
MAX_PAPER_STEPS = 1e8

#: options of the standalone solver and their defaults (a RUN takes none of them)
#: the cell's defaults are the paper's problem (workflow.analysis.cell_problem.CellProblem.paper)
_PAPER = CellProblem.paper()
STANDALONE = dict(model=None, scheme="fast", nx=400, nz=100, dt=None, t_end=T_END, times=None, z=None, W=None,
                  C_liq=pr.C_LIQ, Q0=_PAPER.Q0, V=_PAPER.V, W_top=_PAPER.W_top, H=_PAPER.H, alpha=_PAPER.alpha,
                  W_min=_PAPER.W_min, Lx=_PAPER.Lx, convention=_PAPER.convention, theta=0.5, rtol=3e-2, out=None,
                  json=False, law=_PAPER.law, param=[])


def add_arguments(p) -> None:
    d = STANDALONE
    p.add_argument("run", nargs="?", metavar="RUN",
                   help="run directory (runs/SCENE) or scene name: run the calibrated continuum stage "
                        "(continuum/calibrated.h5); without RUN, the standalone solver below")
    p.add_argument("--model", default=d["model"], help="full (default) or simplified (implied by --W)")
    p.add_argument("--scheme", default=d["scheme"],
                   help=f"fast (adaptive TR-BDF2, default) or paper (theta, dt={PAPER_DT:g})")
    p.add_argument("--nx", type=int, default=d["nx"], help=f"cells in x over [0, Lx] (default {d['nx']})")
    p.add_argument("--nz", type=int, default=d["nz"], help=f"cells in z over [0, H] (full model, default {d['nz']})")
    p.add_argument("--dt", type=float, default=d["dt"],
                   help=f"time step (paper scheme, default {PAPER_DT:g}) or first step (fast scheme)")
    p.add_argument("--t-end", type=float, default=d["t_end"],
                   help=f"final time (default {d['t_end']:g}) if --times is not given")
    p.add_argument("--times", default=d["times"], help="output times t1,t2,... (increasing; default 10 up to t-end)")
    p.add_argument("--z", default=d["z"], help="heights z1,z2 (nearest cell centres; default "
                   + ",".join(f"{z:g}" for z in DEFAULT_Z) + ")")
    p.add_argument("--W", type=float, default=d["W"], help="run the simplified model at band width W")
    p.add_argument("--C-liq", type=float, default=d["C_liq"],
                   help=f"liquid transport coefficient (default {d['C_liq']:g})")
    p.add_argument("--Q0", type=float, default=d["Q0"], help=f"initial uniform liquid content (default {d['Q0']:g})")
    p.add_argument("--V", type=float, default=d["V"], help=f"wall velocity difference (default {d['V']:g})")
    p.add_argument("--W-top", type=float, default=d["W_top"], help=f"band width at the surface (default {d['W_top']:g})")
    p.add_argument("--H", type=float, default=d["H"], help=f"filling height (default {d['H']:g})")
    p.add_argument("--alpha", type=float, default=d["alpha"], help=f"exponent of W(z) (default {d['alpha']:g})")
    p.add_argument("--W-min", type=float, default=d["W_min"], help=f"floor of W(z) (default {d['W_min']:g})")
    p.add_argument("--Lx", type=float, default=d["Lx"], help=f"half width L/2 (default {d['Lx']:g})")
    add_convention(p, d["convention"])
    p.add_argument("--theta", type=float, default=d["theta"],
                   help=f"theta weight f of the paper scheme (default {d['theta']:g})")
    p.add_argument("--rtol", type=float, default=d["rtol"], help=f"tolerance of the fast scheme (default {d['rtol']:g})")
    from workflow.cli.law_args import add_law_arguments

    add_law_arguments(p, d["law"])
    p.add_argument("--out", default=d["out"], help="write Q at the requested times to FILE.h5")
    p.add_argument("--json", action="store_true", help="print the features as JSON on stdout")


def run_stage(a) -> int:
    """`wetshear continuum RUN`: the calibrated continuum runs of the pipeline's continuum stage."""
    given = [k for k, v in STANDALONE.items() if getattr(a, k) != v]
    if given:
        opts = ", ".join("--" + k.replace("_", "-") for k in given)
        raise UserError(f"{opts}: options of the standalone solver; `wetshear continuum RUN` takes none")
    from workflow import layout
    from workflow.analysis.continuum_runs import run_calibrated
    from workflow.cli.run_arg import resolve_run

    run_dir = resolve_run(a.run, need=layout.calibration_file, what="calibration; run `wetshear calibrate RUN`")
    from workflow.locks import acquire
    acquire(run_dir, "continuum")  # one continuum stage per run folder (workflow/locks.py)
    print(run_calibrated(run_dir))
    return 0


def _validate(a):
    model = a.model or ("simplified" if a.W is not None else "full")
    if model not in ("full", "simplified"):
        raise UserError(f"--model: unknown model {model!r} (use full or simplified)")
    if a.scheme not in ("fast", "paper"):
        raise UserError(f"--scheme: unknown scheme {a.scheme!r} (use fast or paper)")
    if a.nx < 2:
        raise UserError(f"--nx must be >= 2, got {a.nx}")
    if a.nz < 2:
        raise UserError(f"--nz must be >= 2, got {a.nz}")
    require_positive(a, "C_liq", "V", "W_top", "H", "W_min", "Lx", "rtol")
    # ranges beyond which the solvers only meet round-off, overflow or a run of years (the
    # paper: C* = 3.1, V = 14.5, H = 8, L/2 = 30, docs/model.md §6)
    in_range(a, "C_liq", 1e-8, 1e3, "the transport coefficient, non-dimensional (the paper's is 3.1)")
    in_range(a, "V", 1e-6, 1e4, "the wall velocity difference, non-dimensional (the paper's is 14.5)")
    in_range(a, "H", 1.0, 1e4, "the filling height in particle diameters")
    in_range(a, "Lx", 1.0, 1e5, "the half width L/2 in particle diameters")
    in_range(a, "rtol", 1e-12, 0.5, "the fast scheme's relative tolerance")
    if not (math.isfinite(a.Q0) and 0 <= a.Q0 < 1):
        raise UserError(f"--Q0 = {a.Q0:g} must lie in [0, 1) (a liquid volume fraction)")
    if a.dt is not None and not (math.isfinite(a.dt) and 1e-9 <= a.dt <= 10):
        raise UserError(f"--dt = {a.dt:g} must lie in [1e-9, 10] (non-dimensional time step)")
    if not 0.0 <= a.theta <= 1.0:
        raise UserError(f"--theta must be in [0, 1], got {a.theta}")
    if a.W is not None:
        if model == "full":
            raise UserError("--W applies to the simplified model (use --model simplified or drop --model)")
        in_range(a, "W", *BAND_WIDTH_RANGE, "the shear-band width in particle diameters")
        if a.z is not None:
            raise UserError("give either --W or --z for the simplified model, not both")
    for name in ("W_top", "W_min"):
        in_range(a, name, *BAND_WIDTH_RANGE, "a shear-band width in particle diameters")
    in_range(a, "alpha", *ALPHA_RANGE, "the exponent of W(z) (2.1); alpha <= 0 makes W grow downwards "
             "and infinite at the plate", lo_open=True)
    times = output_times(a.times, a.t_end)
    zs = floats(a.z, "--z") if a.z is not None else list(DEFAULT_Z)
    if any(not (0.0 <= z <= a.H) for z in zs):
        raise UserError(f"--z values must lie in [0, H={a.H:g}], got {zs}")
    if a.out is not None and not a.out.endswith((".h5", ".hdf5")):
        raise UserError(f"--out must name an HDF5 file (*.h5), got {a.out!r}")
    output_file(a.out, "--out")
    if a.scheme == "paper":        # a fixed step: its count is known before the run (refuse a run of days)
        steps = max(times) / (a.dt if a.dt else PAPER_DT)
        if steps > MAX_PAPER_STEPS:
            raise UserError(f"--scheme paper: {steps:.3g} time steps of {a.dt or PAPER_DT:g} to t = {max(times):g}, more "
                            f"than {MAX_PAPER_STEPS:.0e}; take the fast scheme or a larger --dt")
    from workflow.memory import FULL_BYTES_PER_CELL, SIMPLIFIED_BYTES_PER_CELL, require
    if model == "full":
        require(float(a.nx) * a.nz * (FULL_BYTES_PER_CELL + 16.0 * len(times)), f"--nx {a.nx} --nz {a.nz}")
    else:
        require(float(a.nx) * (SIMPLIFIED_BYTES_PER_CELL + 16.0 * len(times)) * (1 if a.W is not None else len(zs)),
                f"--nx {a.nx}")
    return model, times, zs


def run(a) -> int:
    if a.run is not None:
        return run_stage(a)
    model, times, zs = _validate(a)
    from continuum import laws
    from workflow.cli.law_args import law_from_args

    law, law_params = law_from_args(a)
    if laws.get(law).needs:
        raise UserError(f"--law {law}: needs {', '.join(laws.get(law).needs)}, measured from a DEM run; "
                        f"calibrate a run with it (`wetshear calibrate RUN --law {law}`)")
    from continuum.features import feature_rows
    from continuum.solvers import solve_full, solve_simplified

    common = dict(times=times, C_liq=a.C_liq, Q0=a.Q0, nx=a.nx, Lx=a.Lx, scheme=a.scheme, dt=a.dt,
                  V=a.V, convention=a.convention, f=a.theta, rtol=a.rtol, law=law, law_params=law_params)
    feats, results = [], []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if model == "full":
            res = solve_full(nz=a.nz, H=a.H, W_top=a.W_top, alpha=a.alpha, W_min=a.W_min, **common)
            k = [nearest(res.z, z) for z in zs]
            for kk in k:
                feats += feature_rows(res.x, res.Q[:, kk, :], a.Q0, res.t, z=res.z[kk], W=res.W[kk])
            feats.sort(key=lambda f: f["t"])        # by time, each time's heights in the order asked (stable)
            results.append(res)
            wall, mass = res.wall_s, res.mass.tolist()
        else:
            widths = [(None, a.W)] if a.W is not None else \
                [(z, float(pr.band_width(z, a.W_top, a.H, a.alpha, a.W_min))) for z in zs]
            wall, mass = 0.0, []
            for z, W in widths:
                res = solve_simplified(W=W, **common)
                results.append(res)
                wall += res.wall_s
                mass.append(res.mass.tolist())
                feats += feature_rows(res.x, res.Q, a.Q0, res.t, z=z, W=W)
            if len(mass) == 1:
                mass = mass[0]
            feats.sort(key=lambda f: (f["t"], -1.0 if f["z"] is None else f["z"]))  # by time, then height
    for w in caught:
        print(f"wetshear continuum: warning: {w.message}", file=sys.stderr)
    info = results[0].info
    out = {"model": model, "scheme": a.scheme, "wall_s": wall, "features": feats, "mass": mass,
           "units": "non-dimensional: lengths in d_p, time in 1/gdot_c^s",
           "grid": {"nx": a.nx, "nz": a.nz if model == "full" else None, "Lx": a.Lx,
                    "H": a.H if model == "full" else None},
           "cfl": info.get("cfl"), "steps": info.get("steps"), "substeps": info.get("substeps"),
           "warnings": [str(w.message) for w in caught]}
    if a.out:
        _write_h5(a.out, model, results, a, times)
        out["out"] = a.out
    if a.json:
        print(dumps(out))
    else:
        for f in feats:
            zt = "-" if f["z"] is None else f"{f['z']:.3f}"
            print(f"t={f['t']:<8g} z={zt:<6} W={f['W']:.3f} x_c={f['x_c']} phi={f['phi']}")
        print(f"{model} model, {a.scheme} scheme: {wall:.3f} s")
    return 0


def _write_h5(path, model, results, a, times):
    import h5py

    from workflow.atomic import atomic_path

    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["model"] = model
            h.attrs["scheme"] = a.scheme
            h.attrs["units"] = ("non-dimensional (docs/model.md §2): lengths in d_p, time in 1/gdot_c^s, "
                                "Q = liquid volume per unit volume")
            for key in ("C_liq", "Q0", "V", "W_top", "H", "alpha", "W_min", "Lx", "convention", "theta"):
                h.attrs[key] = getattr(a, key)
            h.attrs["nx"] = a.nx
            if model == "full":
                h.attrs["nz"] = a.nz
            for i, r in enumerate(results):
                g = h if len(results) == 1 else h.create_group(f"run{i}")
                g.create_dataset("t", data=r.t)
                g.create_dataset("x", data=r.x)
                if r.z is not None:
                    g.create_dataset("z", data=r.z)
                g.create_dataset("Q", data=r.Q, compression="gzip")
                g.create_dataset("gdot", data=r.gdot)
                g.create_dataset("mass", data=r.mass)
                if r.W is not None:
                    g.attrs["W"] = r.W
                g.attrs["wall_s"] = r.wall_s
                g.attrs["cfl"] = r.info.get("cfl")
