"""`wetshear calibrate RUN`: least-squares C_liq of the continuum model against the DEM run
(calibrate/calibration.json); with --continuum, the calibrated continuum runs
(continuum/calibrated.h5)."""
from __future__ import annotations

import json
import sys

from workflow import layout
from workflow.atomic import write_json
from workflow.errors import UserError
from workflow.cli.run_arg import resolve_run


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")
    p.add_argument("--continuum", action="store_true",
                   help="run the calibrated continuum tiers (needs calibration.json) instead of calibrating")
    p.add_argument("--variants", action="store_true",
                   help="calibrate and score the beyond-the-paper variants (C_liq(depth), gravity flux) "
                        "-> continuum/variants.json (needs calibration.json)")
    p.add_argument("--nx", type=int, default=120, help="continuum cells in x over L/2 (default 120)")
    p.add_argument("--nz", type=int, default=48, help="continuum cells in z over H (default 48)")
    p.add_argument("--convention", choices=("erf", "paper"), default="erf",
                   help="shear-rate prefactor of (2.2) (default erf: the derivative of the fitted v_y)")
    p.add_argument("--initial", choices=("dem", "uniform"), default="dem",
                   help="continuum initial state: the DEM one (default) or uniform Q0")
    p.add_argument("--profile", choices=("auto", "fit21", "measured"), default="auto",
                   help="band width W(z): the (2.1) fit, the erf-fit W(z) of fit.json, or auto (the (2.1) fit "
                        "when it is sane, default)")
    p.add_argument("--c-range", default="0.01,100", help="search range of C_liq* (default 0.01,100)")
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap samples over snapshots (default 200)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    if args.variants:
        from workflow.analysis.variants import write_variants

        run_dir = resolve_run(args.run, need=layout.calibration_file, what="calibration")
        out = write_variants(run_dir)
        import json as _json
        print(_json.loads(out.read_text())["note"])
        print(out)
        return 0
    if args.continuum:
        from workflow.analysis.continuum_runs import run_calibrated

        run_dir = resolve_run(args.run, need=layout.calibration_file, what="calibration")
        out = run_calibrated(run_dir)
        print(out)
        return 0
    try:
        lo, hi = (float(v) for v in args.c_range.split(","))
    except ValueError:
        raise UserError(f"--c-range: expected two numbers LO,HI, got {args.c_range!r}") from None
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
