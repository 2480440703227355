# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear forecast RUN --calibrate-until T [--calibrate-on OTHER] [--estimator E] [--until TSTAR]`:
C_liq and W(z) from the first T s of shear (of RUN, or of OTHER), the continuum run from RUN's
initial state to its end (or to TSTAR), scored against RUN's DEM (workflow.analysis.forecast).

RUN and OTHER: a run directory, a scene name (runs/SCENE) or a shipped reference directory
(validation/SCENE: checked against its export.json first).  The forecast is written to
RUN's forecast/ folder (for a reference directory: runs/SCENE/forecast/)."""
from __future__ import annotations

import contextlib
import math
import tempfile
from pathlib import Path

from workflow import layout
from workflow.analysis.forecast import ESTIMATORS
from workflow.atomic import dumps, write_json
from workflow.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("run", metavar="RUN", help="run directory, scene name or shipped reference directory to forecast")
    p.add_argument("--calibrate-until", type=float, default=None, metavar="T",
                   help="calibrate on the CG windows of the first T s of shear (each window's last snapshot <= T)")
    p.add_argument("--closure", nargs="?", const="", default=None, metavar="FILE",
                   help="no DEM of the material: C_liq* and W(z) predicted by the closure (FILE, default the shipped "
                        "validation/closure/closure.json) for RUN's scene, solved on RUN's cell from its initial "
                        "window and scored against RUN's DEM (instead of --calibrate-until)")
    p.add_argument("--extrapolate", action="store_true", help="with --closure: predict outside the design's box (flagged)")
    p.add_argument("--calibrate-on", metavar="OTHER", default=None,
                   help="calibrate on this run of the same cell (another seed, a cheaper setting) instead of RUN")
    p.add_argument("--estimator", choices=ESTIMATORS, default="field", help="C_liq estimator (default field)")
    p.add_argument("--until", type=float, metavar="TSTAR", default=None,
                   help="continue the forecast to this paper t* past the run's end (flagged as extrapolation)")
    p.add_argument("--band", choices=("window", "run"), default="window",
                   help="W(z) from the calibration windows (default) or from the calibration run's whole-run "
                        "fit.json (to measure what the later windows add)")
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap samples of the C_liq error (default 200)")
    from workflow.cli.law_args import add_law_arguments

    add_law_arguments(p, auto=True)
    p.add_argument("--prior", metavar="LAWS.json", default=None,
                   help="a law trial of other runs of the same material (`wetshear laws`, laws/laws.json): a law "
                        "parameter the first T s cannot determine is taken from its whole-run fits there (recorded)")
    p.add_argument("--json", action="store_true", help="print the forecast record (without its curves) as JSON")


def open_run(arg: str, stack: contextlib.ExitStack) -> tuple[Path, str, Path]:
    """(run directory to read, its name, the run folder its outputs go to) for a RUN argument; a
    reference directory is verified and staged in a temporary folder that ``stack`` removes."""
    from workflow.cli.run_arg import resolve_run

    from workflow.reference.verify import looks_like_reference

    from workflow.cli.run_arg import _probe

    p = Path(arg)
    if _probe(p, looks_like_reference):          # a hostile path: one line, not a traceback
        from workflow.reference.rederive import stage_reference

        where = stack.enter_context(tempfile.TemporaryDirectory(prefix="wetshear-forecast-"))
        run = stage_reference(Path(where), p)
        return run, run.name, layout.run_dir(run.name)
    run = resolve_run(arg, need=layout.dem_complete)
    for need, what in ((layout.cg_file, "coarse-grained fields; run `wetshear cg RUN`"),
                       (layout.fit_file, "W(z) fit; run `wetshear fit RUN`")):
        if not need(run).exists():
            raise UserError(f"{need(run)}: missing ({what})")
    return run, run.name, run


def same_cell(target, other) -> None:
    """UserError unless ``other`` has ``target``'s particles, shear velocity and fill height (the
    cell width and periodic length may differ: a cheaper cell of the same material)."""
    from workflow.records import RunRecord

    a, b = (RunRecord.from_json(layout.run_json(r)) for r in (target, other))
    for key, what in (("d_p", "particle diameter"), ("V", "shear velocity"), ("H", "fill height")):
        va, vb = getattr(a, key), getattr(b, key)
        if va is None or vb is None or not math.isclose(va, vb, rel_tol=1e-6):
            raise UserError(f"--calibrate-on: {other.name} has {what} {key} = {vb!r}, {target.name} {va!r}; "
                            "a forecast needs the same particles, shear velocity and fill height")


def scores_text(rec: dict) -> str:
    """'x_c error z=3.6 0.034, z=5.4 0.027, D(t) error 0.27 Q0 over t* 10-72': both scores of a forecast."""
    errs = ", ".join(f"{k} {v:.3g}" for k, v in rec["x_c_error"].items())
    d = rec["drain"]["mean_abs_error"]
    return (f"x_c error {errs}, D(t) error {d if d is not None else float('nan'):.3g} Q0 over t* "
            f"{rec['score_window_star'][0]:.3g}-{rec['score_window_star'][1]:.3g}")


def read_prior(path: Path) -> dict:
    """The law trial of --prior, checked before any work: a regular file of at most 50 MB holding
    a JSON object with an 'entries' object (UserError naming it otherwise)."""
    import stat

    from workflow.records import read_json

    try:
        st = Path(path).stat()
    except (OSError, ValueError) as exc:
        raise UserError(f"--prior {layout.short(Path(path))}: {getattr(exc, 'strerror', None) or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise UserError(f"--prior {layout.short(Path(path))}: not a regular file (a law trial's laws.json)")
    if st.st_size > 50e6:
        raise UserError(f"--prior {path}: {st.st_size / 1e6:.3g} MB, not a law trial's laws.json")
    doc = read_json(Path(path), "law trial (`wetshear laws`)")
    if not isinstance(doc, dict) or not isinstance(doc.get("entries"), dict):
        raise UserError(f"--prior {path}: not a law trial (no 'entries' object; `wetshear laws` writes one)")
    return doc


def prior_params(path: Path, law: str, names: list[str], exclude: str) -> dict:
    """{"params", "from", "file"}: the mean whole-run fits of ``names`` of ``law`` in the law trial
    ``path`` over its runs other than ``exclude`` (the forecast's own calibration run)."""
    doc = read_prior(path)
    entry = doc["entries"].get(law)
    if not isinstance(entry, dict):
        raise UserError(f"--prior {path}: holds no trial of law {law} (its laws: {', '.join(map(str, doc['entries']))})")
    whole = entry.get("whole_run") if isinstance(entry.get("whole_run"), dict) else {}
    runs = {r: v for r, v in whole.items() if r != exclude and isinstance(v, dict) and isinstance(v.get("params"), dict)}
    vals = {n: [float(v["params"][n]) for v in runs.values() if isinstance(v["params"].get(n), (int, float))
                and not isinstance(v["params"].get(n), bool) and math.isfinite(v["params"][n])] for n in names}
    missing = [n for n, v in vals.items() if not v]
    if missing:
        raise UserError(f"--prior {path}: no whole-run fit of {missing[0]} of law {law} on a run other than {exclude}")
    return {"params": {n: float(sum(v) / len(v)) for n, v in vals.items()}, "from": sorted(runs), "file": str(path)}


def run_closure(args) -> int:
    """`wetshear forecast RUN --closure [FILE]` (workflow.closure.forecast)."""
    from workflow.cli.closure import closure_file
    from workflow.closure.forecast import closure_forecast
    from workflow.closure.record import read
    from workflow.locks import acquire

    other = [o for o, v in (("--calibrate-until", args.calibrate_until), ("--calibrate-on", args.calibrate_on))
             if v is not None] + (["--law"] if args.law not in (None, "paper") or args.param else [])
    if other:
        raise UserError(f"--closure: {', '.join(other)} calibrate on a DEM; the closure forecast uses none")
    path = closure_file(args.closure or None)
    doc = read(path)
    with contextlib.ExitStack() as stack:
        target, tname, out_run = open_run(args.run, stack)
        if args.until is not None:
            from workflow.analysis.forecast import check_until, paper_times
            from workflow.analysis.inputs import load

            check_until(args.until, float(paper_times(load(target))[-1]), tname)
        out = layout.forecast_dir(out_run) / "forecast_closure.json"
        layout.check_inside(out_run)
        acquire(out_run, "forecast")
        rec = closure_forecast(target, tname, doc, path, extrapolate=args.extrapolate, until_star=args.until)
        write_json(out, rec)
    if args.json:
        print(dumps({k: v for k, v in rec.items() if k != "curves"}, indent=2))
    else:
        print(f"wetshear forecast: {tname} from the closure (C_liq* = {rec['C_liq']:.4g}, no DEM of the material): "
              + scores_text(rec))
        print(out)
    return 0


def _check_memory(args, target: Path, other: Path, tname: str) -> None:
    """--until and --bootstrap estimated before the work (workflow/memory.py): the forecast keeps
    the continuum at every output time to --until (one per CG window interval past the run's
    end), and the bootstrap resamples the calibration's windows."""
    import h5py
    import inspect

    from workflow.analysis.calibrate import calibrate
    from workflow.memory import require_bootstrap, require_output_times

    with h5py.File(layout.cg_file(other), "r") as f:
        n_windows = int(f["t"].shape[0]) if "t" in f else 1
    require_bootstrap(args.bootstrap, n_windows)
    if args.until is None:
        return
    import numpy as np

    from workflow.analysis.forecast import check_until, paper_times
    from workflow.analysis.inputs import load

    tp = paper_times(load(target))
    check_until(args.until, float(tp[-1]), tname)
    step = float(np.median(np.diff(tp))) if tp.size > 1 else 1.0
    extra = (args.until - float(tp[-1])) / step if step > 0 else float("inf")
    grid = {k: inspect.signature(calibrate).parameters[k].default for k in ("nx", "nz")}   # the forecast's grid
    require_output_times(tp.size + extra, grid["nx"], grid["nz"],
                         f"--until {args.until:g} ({extra:.3g} output times past t* = {float(tp[-1]):.4g}, one per "
                         f"{step:.3g} of t*, on {grid['nx']} x {grid['nz']} cells)", "give an earlier --until")


def run(args) -> int:
    from workflow.analysis.forecast import calibrate_until, forecast
    from workflow.locks import acquire

    if args.bootstrap < 0:
        raise UserError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    if args.closure is not None:
        return run_closure(args)
    if args.calibrate_until is None:
        raise UserError("give --calibrate-until T (or --closure: a forecast without a DEM of the material)")
    from continuum import laws
    from workflow.cli.law_args import law_from_args

    law_run = None
    if args.law == "auto":                   # the law the calibration run's trial selected
        with contextlib.ExitStack() as st:
            law_run = open_run(args.calibrate_on or args.run, st)[2]
    law, law_params = law_from_args(args, law_run)
    if args.prior is not None:
        read_prior(Path(args.prior))            # checked before any folder is made
    if laws.get(law).data_over_run:
        raise UserError(f"--law {law}: its data are measured over the whole run, so a forecast from the first T s "
                        "would see the windows it is scored on; use it with `wetshear calibrate` or `wetshear laws`")
    fit_params = [n for n in laws.get(law).shape_names() if n not in law_params]
    T = args.calibrate_until
    if not T > 0:
        raise UserError(f"--calibrate-until {T:g}: must be > 0 (seconds of shear)")
    with contextlib.ExitStack() as stack:
        target, tname, out_run = open_run(args.run, stack)
        if args.calibrate_on is not None:
            other, oname, _ = open_run(args.calibrate_on, stack)
            same_cell(target, other)
        else:
            other, oname = target, tname
        _check_memory(args, target, other, tname)      # refused before the calibration starts
        out = layout.forecast_file(out_run, T, args.estimator, oname, law=law)
        layout.check_inside(out_run)
        acquire(out_run, "forecast")       # one forecast per run folder at a time (workflow/locks.py)
        prior = None
        try:
            cal = calibrate_until(other, T, estimator=args.estimator, n_boot=args.bootstrap, name=oname, band=args.band,
                                  law=law, law_params=law_params, fit_params=fit_params)
        except UserError as exc:
            if not (args.prior and fit_params and "is not determined" in str(exc)):
                raise
            prior = prior_params(Path(args.prior), law, fit_params, exclude=oname)
            prior["why"] = str(exc)
            cal = calibrate_until(other, T, estimator=args.estimator, n_boot=args.bootstrap, name=oname, band=args.band,
                                  law=law, law_params={**law_params, **prior["params"]})
        fc = forecast(target, cal, until_star=args.until, target_name=tname)
        rec = fc.record
        if prior is not None:
            rec["law_prior"] = prior
        write_json(out, rec)
    if args.json:
        print(dumps({k: v for k, v in rec.items() if k != "curves"}, indent=2))
    else:
        print(f"wetshear forecast: {tname} from the first {T:g} s of {oname} ({rec['calibration']['windows']} CG "
              f"windows, {cal.estimator} C_liq* = {rec['C_liq']:.4g} +- {rec['C_liq_err']:.2g}): " + scores_text(rec)
              + (f"; {', '.join(f'{k} = {v:.3g}' for k, v in rec['law_prior']['params'].items())} from the prior "
                 f"{rec['law_prior']['file']} ({', '.join(rec['law_prior']['from'])})" if rec.get("law_prior") else "")
              + (f"; extrapolated to t* = {rec['until_star']:.4g}" if rec["extrapolated"] else ""))
        print(out)
    return 0
