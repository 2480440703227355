"""`wetshear predict --tolerance P --quantity x_c|phi|profile [RUN | --study FILE]`:
the cheapest tier of a measured speed-accuracy study whose error is within P.
`wetshear predict --dem-settings FILE --tolerance P [--quantity C_liq]`: the cheapest DEM setting
whose measured difference from the finest one is within P (workflow.analysis.dem_settings)."""
from __future__ import annotations

from pathlib import Path

from workflow.atomic import dumps
from workflow.errors import UserError


def add_arguments(p):
    p.add_argument("run", nargs="?", metavar="RUN", help="run directory or scene name with a study "
                   "(continuum/study.json)")
    p.add_argument("--study", help="a study.json file instead of RUN")
    p.add_argument("--tolerance", type=float, required=True, help="largest acceptable relative error (e.g. 0.05)")
    p.add_argument("--quantity", default=None, help="error measure: x_c, phi or profile (default x_c) for a "
                   "study; a DEM score (default C_liq) with --dem-settings, or with a study made with "
                   "`wetshear study RUN --dem-settings FILE`")
    p.add_argument("--dem-settings", metavar="FILE", help="a dem_settings.json (`wetshear dem-settings`): pick "
                   "the cheapest DEM setting instead of a modelling tier")
    p.add_argument("--against", default="reference", choices=("reference", "dem"),
                   help="error against the finest continuum reference (default) or the DEM")
    p.add_argument("--json", action="store_true", help="print the decision as JSON")


def _run_dem_settings(args) -> int:
    from workflow.analysis.dem_settings import load_file
    from workflow.analysis.predict import predict_dem_setting

    path = Path(args.dem_settings)
    if path.is_dir():
        raise UserError(f"--dem-settings {path}: is a directory, not a dem_settings.json file")
    doc = load_file(path)
    out = predict_dem_setting(doc, args.tolerance, args.quantity or "C_liq", where=args.dem_settings)
    return _print_choice(out, "setting", args.json)


def _print_choice(out: dict, key: str, as_json: bool) -> int:
    """Print a prediction: JSON, or the chosen ``out[key]`` (or "none") and the reason; exit
    status 0 when something was chosen, 1 when nothing meets the tolerance."""
    if as_json:
        print(dumps(out, indent=2))
    else:
        print(out[key] if out[key] else "none")
        print(out["reason"])
    return 0 if out[key] else 1


def run(args) -> int:
    from workflow.analysis.predict import predict

    if args.dem_settings:
        if args.study or args.run:
            raise UserError("give either --dem-settings FILE or a study (RUN / --study FILE), not both")
        return _run_dem_settings(args)
    args.quantity = args.quantity or "x_c"
    if args.study:
        path = Path(args.study)
    elif args.run:
        from workflow import layout
        from workflow.cli.run_arg import resolve_run
        path = layout.study_file(resolve_run(args.run, need=None))
    else:
        raise UserError("give RUN or --study FILE")
    if path.is_dir():
        raise UserError(f"--study {path}: is a directory, not a study.json file")
    from workflow.analysis.records import read_json
    study = read_json(path, "speed-accuracy study; run `wetshear study RUN`")
    from workflow.analysis.study import QUANTITIES
    if args.quantity not in QUANTITIES and "dem_settings" in study:
        # a DEM score (C_liq, drain_late, ...): the DEM settings the study was given (--dem-settings)
        from workflow.analysis.predict import predict_dem_setting
        out = predict_dem_setting(study["dem_settings"], args.tolerance, args.quantity, where=f"{path} dem_settings")
        return _print_choice(out, "setting", args.json)
    out = predict(study, args.tolerance, args.quantity, args.against)
    return _print_choice(out, "tier", args.json)
