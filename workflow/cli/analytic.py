"""`wetshear analytic drift|diffusion`: analytical split solutions of the simplified model.

drift: characteristics in closed form (Ei); diffusion: heat-kernel convolution in xi (6.1).
Features per requested time as JSON (--json): x_c, phi and (drift) the estimate x_e(t).
"""
from __future__ import annotations

import json
import math
import time

import numpy as np

from workflow.cli.continuum import _num, _times
from workflow.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("kind", help="drift or diffusion")
    p.add_argument("--W", type=float, required=True, help="band width W (> 0)")
    p.add_argument("--times", default=None, help="times t1,t2,... (increasing; default 10 up to t-end)")
    p.add_argument("--t-end", type=float, default=72.0, help="final time if --times is not given")
    p.add_argument("--nx", type=int, default=400, help="cells on [0, Lx] for the profiles (default 400)")
    p.add_argument("--Lx", type=float, default=30.0, help="half width (default 30)")
    p.add_argument("--C-liq", type=float, default=3.099, help="default 3.099")
    p.add_argument("--Q0", type=float, default=6.9e-3, help="initial uniform liquid content")
    p.add_argument("--V", type=float, default=22.73, help="default 22.73")
    p.add_argument("--convention", default="paper", help="paper (default) or erf")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def run(a) -> int:
    if a.kind not in ("drift", "diffusion"):
        raise UserError(f"unknown analytic solution {a.kind!r} (use drift or diffusion)")
    if not (math.isfinite(a.W) and a.W > 0):
        raise UserError(f"--W must be positive, got {a.W}")
    if a.nx < 2:
        raise UserError(f"--nx must be >= 2, got {a.nx}")
    for name in ("Lx", "C_liq", "V"):
        v = getattr(a, name)
        if not (math.isfinite(v) and v > 0):
            raise UserError(f"--{name.replace('_', '-')} must be positive, got {v}")
    if not (math.isfinite(a.Q0) and a.Q0 > 0):
        raise UserError(f"--Q0 must be positive, got {a.Q0}")
    if a.convention not in ("paper", "erf"):
        raise UserError(f"--convention: unknown convention {a.convention!r}")
    times = _times(a)

    from continuum import analytic as an
    from continuum.features import accumulated_liquid, peak_location

    kw = dict(W=a.W, C_liq=a.C_liq, V=a.V, Q0=a.Q0, convention=a.convention)
    x = (np.arange(a.nx) + 0.5) * a.Lx / a.nx
    t0 = time.perf_counter()
    if a.kind == "drift":
        Q = an.drift_solution(x, np.asarray(times), **kw)
        xe = an.drift_peak_estimate(np.asarray(times), **{k: v for k, v in kw.items()})
    else:
        Q = an.diffusion_solution(x, np.asarray(times), **kw)
        xe = None
    xc = peak_location(x, Q, a.Q0)
    phi = accumulated_liquid(x, Q, a.Q0)
    wall = time.perf_counter() - t0
    feats = []
    for i, t in enumerate(times):
        f = dict(t=t, z=None, W=a.W, x_c=_num(xc[i]), phi=_num(phi[i]),
                 peclet=_num(an.peclet(xc[i], a.W)) if math.isfinite(xc[i]) else None)
        if xe is not None:
            f["x_e"] = _num(xe[i])
        feats.append(f)
    out = {"model": a.kind, "scheme": "analytic", "wall_s": wall, "features": feats,
           "mass": (Q.sum(axis=1) * a.Lx / a.nx).tolist(), "x_c0": float(np.sqrt(1.5) * a.W),
           "units": "non-dimensional: lengths in d_p, time in 1/gdot_c^s"}
    if a.json:
        print(json.dumps(out))
    else:
        for f in feats:
            print(" ".join(f"{k}={v}" for k, v in f.items()))
        print(f"analytic {a.kind}: {wall:.3f} s")
    return 0
