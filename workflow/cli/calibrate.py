# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear calibrate RUN`: least-squares C_liq of the continuum model against the DEM run
(calibrate/calibration.json; needs cg/fit.json).  The calibrated runs are the next stage,
`wetshear continuum RUN`."""
from __future__ import annotations

import math

from workflow import layout
from workflow.atomic import dumps, write_json
from workflow.cli.args import C_RANGE_LIMITS, C_RANGE_MAX_DECADES, add_convention, pair
from workflow.cli.run_arg import resolve_run
from workflow.analysis.estimators.result import C_RANGE_DEFAULT
from workflow.errors import UserError
from workflow.locks import acquire


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")
    p.add_argument("--nx", type=int, default=120, help="continuum cells in x over L/2 (default 120)")
    p.add_argument("--nz", type=int, default=48, help="continuum cells in z over H (default 48)")
    add_convention(p, "paper", ", erf being the derivative of the fitted v_y; C_liq is reported in the paper's "
                   "convention either way, C_liq_erf = sqrt(2) C_liq beside it")
    p.add_argument("--initial", choices=("dem", "uniform"), default="dem",
                   help="continuum initial state: the DEM one (default) or uniform Q0")
    p.add_argument("--profile", choices=("auto", "fit21", "measured"), default="auto",
                   help="band width W(z): the (2.1) fit, the erf-fit W(z) of fit.json, or auto (the (2.1) fit "
                        "when it is sane, default)")
    p.add_argument("--c-range", default="{:g},{:g}".format(*C_RANGE_DEFAULT),
                   help="search range of C_liq* (default %(default)s)")
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap samples over snapshots (default 200)")
    p.add_argument("--estimators", metavar="LIST", default=None,
                   help="C_liq estimators to evaluate beside the field fit: comma-separated among field, drain, "
                        "xc, micro, or all (default all; micro needs the burst dumps, and is skipped with a note "
                        "when they are missing unless named here)")
    p.add_argument("--no-smooth", action="store_true",
                   help="compare the continuum with the CG fields without applying the CG kernel and the time "
                        "windows to it (the old comparison)")
    p.add_argument("--t-range", metavar="T0,T1", default=None,
                   help="fit only shear times T0..T1 (seconds since shear start), the continuum starting from "
                        "the DEM field at T0; written to calibrate/calibration_tT0-T1.json (the run's "
                        "calibration.json is left alone)")
    p.add_argument("--calibrate-until", type=float, metavar="T", default=None,
                   help="fit the CG windows of the first T s of shear (each window's last snapshot <= T), the "
                        "calibration that forecasts the run (docs/workflow.md, \"How much DEM is enough\"); "
                        "written to calibration.json with the whole run's field fit beside it (C_liq_whole_run)")
    from workflow.cli.law_args import add_law_arguments

    add_law_arguments(p, auto=True)
    p.add_argument("--json", action="store_true",
                   help='print {"convention": "paper", "estimators": {NAME: {"C_liq", "C_liq_err", "conditioning", '
                        '...}}} (calibration.json holds the same)')


def run(args) -> int:
    lo, hi = pair(args.c_range, "--c-range")
    (c_min, c_max), decades = C_RANGE_LIMITS, C_RANGE_MAX_DECADES
    if not (c_min <= lo < hi <= c_max and math.log10(hi / lo) <= decades):
        raise UserError(f"--c-range {args.c_range}: give {c_min:g} <= LO < HI <= {c_max:g} spanning at most "
                        f"{decades:g} decades (C_liq* is non-dimensional, about 3 in the paper; the scan "
                        "resolves 0.025 decades)")
    if args.bootstrap < 0:
        raise UserError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    for name in ("nx", "nz"):
        if getattr(args, name) < 2:
            raise UserError(f"--{name} must be >= 2, got {getattr(args, name)}")
    from workflow.cli.law_args import law_from_args

    from continuum import laws as _laws
    from workflow.cli.law_args import selected_law

    run_for_law = resolve_run(args.run, need=layout.fit_file, what="W(z) fit; run `wetshear fit RUN_DIR`") \
        if args.law == "auto" else None
    law, law_params = law_from_args(args, run_for_law)
    selection = selected_law(run_for_law)[1] if args.law == "auto" else None
    fit_params = [n for n in _laws.get(law).shape_names() if n not in law_params]   # the rest is fitted
    from workflow.memory import FULL_BYTES_PER_CELL, require
    require(float(args.nx) * args.nz * FULL_BYTES_PER_CELL * 4, f"--nx {args.nx} --nz {args.nz}")
    from workflow.analysis.calibrate import calibrate
    from workflow.analysis.inputs import load

    run_dir = resolve_run(args.run, need=layout.fit_file, what="W(z) fit; run `wetshear fit RUN_DIR`")
    acquire(run_dir, "calibrate")  # one calibrate per run folder (workflow/locks.py)
    dem = load(run_dir)
    from workflow.memory import require_bootstrap
    require_bootstrap(args.bootstrap, int(dem.t.size))     # before the fits (workflow/memory.py)
    from workflow.analysis.estimators import NAMES, parse_names

    t_range = None
    if args.t_range is not None:
        from workflow.analysis.time_window import parse_range
        t_range = parse_range(args.t_range)
    names = parse_names(args.estimators) if args.estimators is not None else list(NAMES)
    cal = calibrate(dem, nx=args.nx, nz=args.nz, convention=args.convention, initial=args.initial,
                    profile=args.profile, c_lo=lo, c_hi=hi, n_boot=args.bootstrap, smooth=not args.no_smooth,
                    estimators=names, required=names if args.estimators is not None else (),
                    t_range=t_range, until_s=args.calibrate_until, law=law, law_params=law_params,
                    fit_params=fit_params).to_json()
    if selection is not None:       # why this law (calibration.json "law_selection")
        cal["law_selection"] = {k: selection.get(k) for k in ("law", "reason", "file")}
    out_file = layout.calibration_file(run_dir)
    if t_range is not None:
        out_file = out_file.with_name(f"calibration_t{t_range[0]:g}-{t_range[1]:g}.json")
    write_json(out_file, cal)
    if args.json:
        out = {"convention": cal["convention"], "estimators": {n: cal["estimators"][n] for n in names
                                                               if n in cal["estimators"]}}
        if cal["estimators_unavailable"]:
            out["estimators_unavailable"] = cal["estimators_unavailable"]
        print(dumps(out, indent=2))
    else:
        err = "n/a" if cal["C_liq_err"] is None else f"{cal['C_liq_err']:.2g}"
        print(f"C_liq* = {cal['C_liq']:.4g} +- {err} (paper convention; erf {cal['C_liq_erf']:.4g}; "
              f"C_liq = {cal['C_liq_m2']:.3g} m^2; {cal['fit']['n_snapshots']} snapshots, rms residual "
              f"{cal['fit']['rms_residual']:.3g} Q0, {'kernel-consistent' if cal['smoothing']['applied'] else 'unsmoothed'})"
              + ("  WARNING: at the search bound" if cal["fit"]["at_bound"] else "")
              + (f"; first {args.calibrate_until:g} s of shear (whole run: {cal['C_liq_whole_run']:.4g})"
                 if cal.get("until_s") is not None else ""))
        for n, e in cal["estimators"].items():
            cond = ", ".join(f"{k} {v:+.0%}" for k, v in e["conditioning"].items() if v is not None)
            err = "n/a" if e["C_liq_err"] is None else f"{e['C_liq_err']:.2g}"  # None: not estimated (--bootstrap 0)
            print(f"  {n:6s} C_liq* = {e['C_liq']:.4g} +- {err}   conditioning: {cond}"
                  + (f"\n         WARNING: {e['warning']}" if e.get("warning") else ""))
        for n, why in cal["estimators_unavailable"].items():
            print(f"  {n:6s} not evaluated: {why}")
        from workflow.analysis.ensemble import spread_text
        from workflow.analysis.ensemble import load_ensemble
        ens = load_ensemble(layout.runs_root(), run_dir.name)   # runs/SCENE-ensemble (wetshear ensemble)
        for n in cal["estimators"] if ens else ():
            if spread_text(ens, n):
                print(f"  {n:6s} over the seed runs: {spread_text(ens, n)}")
        print(out_file)
    return 0
