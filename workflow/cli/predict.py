# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear predict --tolerance P --quantity x_c|phi|profile [RUN | --study FILE]`:
the cheapest tier of a measured speed-accuracy study whose error is within P.
`wetshear predict --dem-settings FILE --tolerance P [--quantity C_liq]`: the cheapest DEM setting
whose measured difference from the finest one is within P (workflow.analysis.dem_settings)."""
from __future__ import annotations

from pathlib import Path

from workflow.atomic import dumps
from workflow.errors import UserError


def add_arguments(p):
    p.add_argument("run", nargs="*", metavar="RUN", help="run directory or scene name with a study "
                   "(continuum/study.json); with --quantity forecast: runs, reference directories or "
                   "forecast.json files of forecast trades (`wetshear forecast-trade`)")
    p.add_argument("--study", help="a study.json file instead of RUN")
    p.add_argument("--tolerance", type=float, required=True, help="largest acceptable relative error (e.g. 0.05)")
    p.add_argument("--quantity", default=None, help="error measure: x_c, phi or profile (default x_c) for a "
                   "study; forecast: the cheapest calibration length T (forecast.json); a DEM score (default C_liq) with --dem-settings, or with a study made with "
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
    doc = _named("--dem-settings", load_file, path)
    out = predict_dem_setting(doc, args.tolerance, args.quantity or "C_liq", where=args.dem_settings)
    return _print_choice(out, "setting", args.json)


def _named(option: str, read, *a):
    """read(*a), its refusal (a missing or unreadable file) naming the option that gave the file."""
    try:
        return read(*a)
    except UserError as exc:
        msg = str(exc)
        raise UserError(msg if msg.startswith(option) else f"{option}: {msg}") from None


def _print_choice(out: dict, key: str, as_json: bool) -> int:
    """Print a prediction: JSON, or the chosen ``out[key]`` (or "none") and the reason; exit
    status 0 when something was chosen, 1 when nothing meets the tolerance."""
    if as_json:
        print(dumps(out, indent=2))
    else:
        print(out[key] if out[key] else "none")
        print(out["reason"])
    return 0 if out[key] else 1


def _forecast_doc(arg: str) -> dict:
    """forecast.json of a RUN argument: the file itself, a reference directory holding one, or a
    run's forecast/forecast.json (a reference directory is checked against its export.json)."""
    from workflow import layout
    from workflow.records import read_json

    p = Path(arg)
    if p.is_file():
        return read_json(p, "forecast trade; run `wetshear forecast-trade RUN ...`")
    from workflow.reference.verify import looks_like_reference, verify
    if looks_like_reference(p):
        verify(p)
        return read_json(p / "forecast.json", "forecast trade of the reference directory")
    from workflow.cli.run_arg import resolve_run
    return read_json(layout.forecast_trade_file(resolve_run(arg, need=None)),
                     "forecast trade; run `wetshear forecast-trade RUN ...`")


def _run_forecast(args) -> int:
    from workflow.analysis.forecast_trade import choose

    if not args.run:
        raise UserError("--quantity forecast: give RUN (a run, a reference directory or a forecast.json)")
    from workflow.analysis.predict import check_trade

    docs = [check_trade(_forecast_doc(a), a) for a in args.run]   # every field choose() reads, typed
    merged = docs[0] if len(docs) == 1 else {
        "x_c_error": {}, "cross_seed": {}, "cost": {}, "seed_spread": {},
        "cheap_cell": [r for d in docs for r in d.get("cheap_cell", [])]}
    if len(docs) > 1:   # one route = (estimator, T): its worst error over every document
        for d in docs:
            for key in ("x_c_error", "cross_seed"):
                for est, by_T in d[key].items():
                    for T, v in by_T.items():
                        cur = merged[key].setdefault(est, {}).get(T)
                        merged[key][est][T] = v if cur is None else (cur if v is None else max(cur, v))
            for T, c in d["cost"].items():
                merged["cost"].setdefault(T, {}).update(c)
            for k, v in (d.get("seed_spread") or {}).items():
                cur = merged["seed_spread"].get(k)
                merged["seed_spread"][k] = v if cur is None else max(cur, v or 0)
    out = choose(merged, args.tolerance)
    out["quantity"] = "forecast"
    out["candidates"] = out.get("candidates", [])
    if args.json:
        print(dumps(out, indent=2))
    else:
        print(out["route"] or "none")
        print(out["reason"])
    return 0 if out["route"] else 1


def run(args) -> int:
    from workflow.analysis.predict import predict

    if args.quantity == "forecast":
        if args.dem_settings or args.study:
            raise UserError("--quantity forecast reads forecast trades (RUN ...), not --dem-settings or --study")
        return _run_forecast(args)
    if len(args.run) > 1:
        raise UserError(f"give one RUN, got {len(args.run)} (several only with --quantity forecast)")
    args.run = args.run[0] if args.run else None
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
    from workflow.records import read_json
    study = _named("--study", read_json, path, "speed-accuracy study; run `wetshear study RUN`") if args.study else \
        read_json(path, "speed-accuracy study; run `wetshear study RUN`")
    from workflow.analysis.study import QUANTITIES
    if args.quantity not in QUANTITIES and "dem_settings" in study:
        # a DEM score (C_liq, drain_late, ...): the DEM settings the study was given (--dem-settings)
        from workflow.analysis.predict import predict_dem_setting
        out = predict_dem_setting(study["dem_settings"], args.tolerance, args.quantity, where=f"{path} dem_settings")
        return _print_choice(out, "setting", args.json)
    out = predict(study, args.tolerance, args.quantity, args.against)
    return _print_choice(out, "tier", args.json)
