"""`wetshear continuum`: solve the full (3.1) or simplified (5.1) continuum model.

Non-dimensional units (lengths in d_p, time in 1/gdot_c^s).  Prints features (x_c, phi per
requested time and height) as JSON with --json; --out FILE.h5 stores Q at the requested times.
"""
from __future__ import annotations

import json
import math
import sys
import warnings

import numpy as np

from workflow.errors import UserError

DEFAULT_Z = (3.6, 5.4)


def _floats(text: str, name: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError:
        raise UserError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UserError(f"{name}: give at least one value")
    if not all(math.isfinite(v) for v in vals):
        raise UserError(f"{name}: values must be finite, got {text!r}")
    return vals


def _times(a) -> list[float]:
    """Output times from --times t1,t2,... (>= 0, strictly increasing) or 10 steps to --t-end."""
    if a.times is not None:
        times = _floats(a.times, "--times")
    else:
        if not (math.isfinite(a.t_end) and a.t_end > 0):
            raise UserError(f"--t-end must be positive, got {a.t_end}")
        times = [a.t_end * k / 10 for k in range(1, 11)]
    if any(t < 0 for t in times):
        raise UserError(f"--times must be >= 0, got {times}")
    if any(b <= c for c, b in zip(times, times[1:])):
        raise UserError(f"--times must be strictly increasing, got {times}")
    return times


def add_arguments(p) -> None:
    p.add_argument("--model", default=None, help="full (default) or simplified (implied by --W)")
    p.add_argument("--scheme", default="fast", help="fast (adaptive TR-BDF2, default) or paper (theta, dt=1e-4)")
    p.add_argument("--nx", type=int, default=400, help="cells in x over [0, Lx] (default 400)")
    p.add_argument("--nz", type=int, default=100, help="cells in z over [0, H] (full model, default 100)")
    p.add_argument("--dt", type=float, default=None,
                   help="time step (paper scheme, default 1e-4) or first step (fast scheme)")
    p.add_argument("--t-end", type=float, default=72.0, help="final time (default 72) if --times is not given")
    p.add_argument("--times", default=None, help="output times t1,t2,... (increasing; default 10 up to t-end)")
    p.add_argument("--z", default=None, help="heights z1,z2 (nearest cell centres; default 3.6,5.4)")
    p.add_argument("--W", type=float, default=None, help="run the simplified model at band width W")
    p.add_argument("--C-liq", type=float, default=3.099, help="liquid transport coefficient (default 3.099)")
    p.add_argument("--Q0", type=float, default=6.9e-3, help="initial uniform liquid content (default 6.9e-3)")
    p.add_argument("--V", type=float, default=22.73, help="wall velocity difference (default 22.73)")
    p.add_argument("--W-top", type=float, default=4.0, help="band width at the surface (default 4)")
    p.add_argument("--H", type=float, default=8.0, help="filling height (default 8)")
    p.add_argument("--alpha", type=float, default=0.88, help="exponent of W(z) (default 0.88)")
    p.add_argument("--W-min", type=float, default=1.5, help="floor of W(z) (default 1.5)")
    p.add_argument("--Lx", type=float, default=30.0, help="half width L/2 (default 30)")
    p.add_argument("--convention", default="paper", help="shear-rate prefactor: paper (default) or erf")
    p.add_argument("--theta", type=float, default=0.5, help="theta weight f of the paper scheme (default 0.5)")
    p.add_argument("--rtol", type=float, default=3e-2, help="tolerance of the fast scheme (default 3e-2)")
    p.add_argument("--out", default=None, help="write Q at the requested times to FILE.h5")
    p.add_argument("--json", action="store_true", help="print the features as JSON on stdout")


def _validate(a):
    model = a.model or ("simplified" if a.W is not None else "full")
    if model not in ("full", "simplified"):
        raise UserError(f"--model: unknown model {model!r} (use full or simplified)")
    if a.scheme not in ("fast", "paper"):
        raise UserError(f"--scheme: unknown scheme {a.scheme!r} (use fast or paper)")
    if a.convention not in ("paper", "erf"):
        raise UserError(f"--convention: unknown convention {a.convention!r} (use paper or erf)")
    if a.nx < 2:
        raise UserError(f"--nx must be >= 2, got {a.nx}")
    if a.nz < 2:
        raise UserError(f"--nz must be >= 2, got {a.nz}")
    for name in ("C_liq", "V", "W_top", "H", "W_min", "Lx", "rtol"):
        v = getattr(a, name)
        if not (math.isfinite(v) and v > 0):
            raise UserError(f"--{name.replace('_', '-')} must be positive, got {v}")
    if not (math.isfinite(a.Q0) and a.Q0 >= 0):
        raise UserError(f"--Q0 must be >= 0, got {a.Q0}")
    if a.dt is not None and not (math.isfinite(a.dt) and a.dt > 0):
        raise UserError(f"--dt must be positive, got {a.dt}")
    if not 0.0 <= a.theta <= 1.0:
        raise UserError(f"--theta must be in [0, 1], got {a.theta}")
    if a.W is not None:
        if model == "full":
            raise UserError("--W applies to the simplified model (use --model simplified or drop --model)")
        if not (math.isfinite(a.W) and a.W > 0):
            raise UserError(f"--W must be positive, got {a.W}")
        if a.z is not None:
            raise UserError("give either --W or --z for the simplified model, not both")
    times = _times(a)
    zs = _floats(a.z, "--z") if a.z is not None else list(DEFAULT_Z)
    if any(not (0.0 <= z <= a.H) for z in zs):
        raise UserError(f"--z values must lie in [0, H={a.H:g}], got {zs}")
    if a.out is not None and not a.out.endswith((".h5", ".hdf5")):
        raise UserError(f"--out must name an HDF5 file (*.h5), got {a.out!r}")
    return model, times, zs


def run(a) -> int:
    model, times, zs = _validate(a)
    from continuum import profiles as pr
    from continuum.features import accumulated_liquid, peak_location
    from continuum.solvers import solve_full, solve_simplified

    common = dict(times=times, C_liq=a.C_liq, Q0=a.Q0, nx=a.nx, Lx=a.Lx, scheme=a.scheme, dt=a.dt,
                  V=a.V, convention=a.convention, f=a.theta, rtol=a.rtol)
    feats, results = [], []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if model == "full":
            res = solve_full(nz=a.nz, H=a.H, W_top=a.W_top, alpha=a.alpha, W_min=a.W_min, **common)
            k = [int(np.argmin(np.abs(res.z - z))) for z in zs]
            xc = peak_location(res.x, res.Q[:, k, :], a.Q0)
            phi = accumulated_liquid(res.x, res.Q[:, k, :], a.Q0)
            for it, t in enumerate(res.t):
                for j, kk in enumerate(k):
                    feats.append(dict(t=float(t), z=float(res.z[kk]), W=float(res.W[kk]),
                                      x_c=_num(xc[it, j]), phi=_num(phi[it, j])))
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
                xc = peak_location(res.x, res.Q, a.Q0)
                phi = accumulated_liquid(res.x, res.Q, a.Q0)
                for it, t in enumerate(res.t):
                    feats.append(dict(t=float(t), z=z, W=W, x_c=_num(xc[it]), phi=_num(phi[it])))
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
        print(json.dumps(out))
    else:
        for f in feats:
            zt = "-" if f["z"] is None else f"{f['z']:.3f}"
            print(f"t={f['t']:<8g} z={zt:<6} W={f['W']:.3f} x_c={f['x_c']} phi={f['phi']}")
        print(f"{model} model, {a.scheme} scheme: {wall:.3f} s")
    return 0


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _write_h5(path, model, results, a, times):
    import h5py

    from workflow.atomic import atomic_path

    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["model"] = model
            h.attrs["scheme"] = a.scheme
            h.attrs["units"] = ("non-dimensional (MODEL.md 2): lengths in d_p, time in 1/gdot_c^s, "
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
