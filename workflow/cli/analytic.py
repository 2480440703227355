# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear analytic drift|diffusion`: analytical split solutions of the simplified model.

drift: characteristics in closed form (Ei); diffusion: heat-kernel convolution in xi (6.1).
Features per requested time as JSON (--json): x_c, phi and (drift) the estimate x_e(t).
"""
from __future__ import annotations

import time

import numpy as np

from continuum import profiles as pr
from workflow.atomic import dumps
from workflow.cli.args import (BAND_WIDTH_RANGE, add_convention, finite_or_none, in_range,
                               output_times, require_positive)
from workflow.cli.continuum import T_END
from workflow.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("kind", help="drift or diffusion")
    p.add_argument("--W", type=float, required=True, help="band width W (> 0)")
    p.add_argument("--times", default=None, help="times t1,t2,... (increasing; default 10 up to t-end)")
    p.add_argument("--t-end", type=float, default=T_END, help=f"final time if --times is not given (default {T_END:g})")
    p.add_argument("--nx", type=int, default=400, help="cells on [0, Lx] for the profiles (default 400)")
    p.add_argument("--Lx", type=float, default=pr.HALF_WIDTH, help=f"half width (default {pr.HALF_WIDTH:g})")
    p.add_argument("--C-liq", type=float, default=pr.C_LIQ,
                   help=f"liquid transport coefficient (default {pr.C_LIQ:g})")
    p.add_argument("--Q0", type=float, default=pr.Q0_PAPER,
                   help=f"initial uniform liquid content (default {pr.Q0_PAPER:g})")
    p.add_argument("--V", type=float, default=pr.V_PAPER, help=f"wall velocity difference (default {pr.V_PAPER:g})")
    add_convention(p, "paper")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def run(a) -> int:
    if a.kind not in ("drift", "diffusion"):
        raise UserError(f"unknown analytic solution {a.kind!r} (use drift or diffusion)")
    in_range(a, "W", *BAND_WIDTH_RANGE, "the shear-band width in particle diameters")
    if a.nx < 2:
        raise UserError(f"--nx must be >= 2, got {a.nx}")
    require_positive(a, "Lx", "C_liq", "V", "Q0")
    times = output_times(a.times, a.t_end)
    from workflow.memory import SIMPLIFIED_BYTES_PER_CELL, require
    require(float(a.nx) * (SIMPLIFIED_BYTES_PER_CELL + 16.0 * len(times)), f"--nx {a.nx}")

    from continuum import analytic as an
    from continuum.features import feature_rows
    from continuum.grid import centres

    kw = dict(W=a.W, C_liq=a.C_liq, V=a.V, Q0=a.Q0, convention=a.convention)
    x = centres(a.nx, a.Lx)
    t0 = time.perf_counter()
    if a.kind == "drift":
        Q = an.drift_solution(x, np.asarray(times), **kw)
        xe = an.drift_peak_estimate(np.asarray(times), **kw)
    else:
        Q = an.diffusion_solution(x, np.asarray(times), **kw)
        xe = None
    feats = feature_rows(x, Q, a.Q0, times, W=a.W)
    wall = time.perf_counter() - t0
    for i, f in enumerate(feats):           # the local Peclet number at the peak, the drift estimate
        f["peclet"] = finite_or_none(an.peclet(f["x_c"], a.W)) if f["x_c"] is not None else None
        if xe is not None:
            f["x_e"] = finite_or_none(xe[i])
    out = {"model": a.kind, "scheme": "analytic", "wall_s": wall, "features": feats,
           "mass": (Q.sum(axis=1) * a.Lx / a.nx).tolist(), "x_c0": float(pr.initial_peak_location(a.W)),
           "units": "non-dimensional: lengths in d_p, time in 1/gdot_c^s"}
    if a.json:
        print(dumps(out))
    else:
        for f in feats:
            print(" ".join(f"{k}={v}" for k, v in f.items()))
        print(f"analytic {a.kind}: {wall:.3f} s")
    return 0
