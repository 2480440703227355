"""`wetshear calibrate RUN`: least-squares C_liq of the continuum model against the DEM run
(calibrate/calibration.json; needs cg/fit.json).  The calibrated runs are the next stage,
`wetshear continuum RUN`."""
from __future__ import annotations

import json
import sys

from workflow import layout
from workflow.atomic import write_json
from workflow.cli.args import add_convention, pair
from workflow.cli.run_arg import resolve_run
from workflow.errors import UserError


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")
    p.add_argument("--nx", type=int, default=120, help="continuum cells in x over L/2 (default 120)")
    p.add_argument("--nz", type=int, default=48, help="continuum cells in z over H (default 48)")
    add_convention(p, "erf", ", erf being the derivative of the fitted v_y")
    p.add_argument("--initial", choices=("dem", "uniform"), default="dem",
                   help="continuum initial state: the DEM one (default) or uniform Q0")
    p.add_argument("--profile", choices=("auto", "fit21", "measured"), default="auto",
                   help="band width W(z): the (2.1) fit, the erf-fit W(z) of fit.json, or auto (the (2.1) fit "
                        "when it is sane, default)")
    p.add_argument("--c-range", default="0.01,100", help="search range of C_liq* (default 0.01,100)")
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap samples over snapshots (default 200)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    lo, hi = pair(args.c_range, "--c-range")
    if args.bootstrap < 0:
        raise UserError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    from workflow.analysis.calibrate import calibrate
    from workflow.analysis.inputs import load

    run_dir = resolve_run(args.run, need=layout.fit_file, what="W(z) fit; run `wetshear fit RUN_DIR`")
    dem = load(run_dir)
    cal = calibrate(dem, nx=args.nx, nz=args.nz, convention=args.convention, initial=args.initial,
                    profile=args.profile,
                    c_lo=lo, c_hi=hi, n_boot=args.bootstrap).to_json()
    write_json(layout.calibration_file(run_dir), cal)
    if args.json:
        json.dump(cal, sys.stdout, indent=2)
        print()
    else:
        print(f"C_liq* = {cal['C_liq']:.4g} +- {cal['C_liq_err']:.2g}  (C_liq = {cal['C_liq_m2']:.3g} m^2; "
              f"{cal['fit']['n_snapshots']} snapshots, rms residual {cal['fit']['rms_residual']:.3g} Q0)"
              + ("  WARNING: at the search bound" if cal["fit"]["at_bound"] else ""))
        print(layout.calibration_file(run_dir))
    return 0
