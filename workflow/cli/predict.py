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


def _impossible(where: str, path: str, value, what: str) -> UserError:
    return UserError(f"{where}: field '{path}' is {value!r:.40}: {what}; not a forecast trade as "
                     "`wetshear forecast-trade` writes it; make it again")


def _check_values(doc: dict, where: str) -> None:
    """UserError naming the first value of a forecast trade (already type-checked by
    analysis.predict.check_trade) that no trade can hold: an error or a seed spread that is not a
    finite number >= 0 (or null), a cost that is negative or not finite, a calibration length T
    (the keys of the error and cost tables) that is not a positive number of seconds."""
    import math

    def error(v, path):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise _impossible(where, path, v, "an error is a finite number >= 0 (or null)")

    def length(T, path):
        try:
            ok = math.isfinite(float(T)) and float(T) > 0
        except ValueError:
            ok = False
        if not ok:
            raise _impossible(where, path, T, "a calibration length T is a positive number of seconds")

    def cost(c, path):
        for k in ("particle_steps", "wall_s", "shear_s"):
            v = c.get(k)
            if v is not None and not (math.isfinite(v) and (v >= 0 if k == "wall_s" else v > 0)):
                raise _impossible(where, f"{path}.{k}", v, f"a cost's {k} is a finite number "
                                  + (">= 0" if k == "wall_s" else "> 0"))

    tables = [("", {"x_c_error": doc["x_c_error"], "cross_seed": doc["cross_seed"]})]
    tables += [(f"by_law.{law}.", t) for law, t in (doc.get("by_law") or {}).items()]
    for prefix, t in tables:
        for key in ("x_c_error", "cross_seed", "D_error", "D_cross_seed"):
            for est, by_T in (t.get(key) or {}).items():
                if not isinstance(by_T, dict):
                    continue
                for T, v in by_T.items():
                    length(T, f"{prefix}{key}.{est}.{T}")
                    error(v if isinstance(v, (int, float)) and not isinstance(v, bool) else None,
                          f"{prefix}{key}.{est}.{T}")
    for T, by_run in doc["cost"].items():
        length(T, f"cost.{T}")
        for run, c in by_run.items():
            cost(c, f"cost.{T}.{run}")
    for i, r in enumerate(doc.get("forecasts") or []):
        error(r.get("drain_mean_abs_error"), f"forecasts[{i}].drain_mean_abs_error")
        if r.get("T_s") is not None:
            length(r["T_s"], f"forecasts[{i}].T_s")
    for i, r in enumerate(doc.get("cheap_cell") or []):
        for k in ("x_c_error_worst", "drain_mean_abs_error"):
            error(r.get(k), f"cheap_cell[{i}].{k}")
        if r.get("dem_cost") is not None:
            cost(r["dem_cost"], f"cheap_cell[{i}].dem_cost")
    for k, v in (doc.get("seed_spread") or {}).items():
        error(v, f"seed_spread.{k}")
    d = doc.get("D_seed_spread")
    if isinstance(d, (int, float)) and not isinstance(d, bool):
        error(d, "D_seed_spread")


def _scene_of(doc: dict, where: str) -> str:
    """The scene of a forecast trade: its seed runs' scene (a run name's -sN dropped); one line
    when the trade names no runs or runs of several scenes."""
    from workflow import layout

    runs = doc.get("runs")
    if not (isinstance(runs, list) and runs and all(isinstance(r, str) and r for r in runs)):
        raise UserError(f"{where}: field 'runs' is {runs!r:.60}, not the list of the trade's seed runs: which scene "
                        "it forecasts is unknown, so it is not merged with another trade; make it again")
    scenes = sorted({layout.base_scene(r) for r in runs})
    if len(scenes) > 1:
        raise UserError(f"{where}: field 'runs' names runs of several scenes ({', '.join(runs)}); a trade is "
                        "over the seeds of one scene")
    return scenes[0]


def _max(a, b):
    """The worse of two errors (None: not scored)."""
    return b if a is None else (a if b is None else max(a, b))


def _merge(docs: list[dict]) -> dict:
    """Forecast trades of one scene as one: every route's worst error (x_c, cross-seed, per law)
    over the documents, their forecasts and cheap cells (the rows candidates() takes the D(t)
    scores from: without them no route of a merged trade would pass), the costs and the largest
    seed spread."""
    merged = {"x_c_error": {}, "cross_seed": {}, "cost": {}, "seed_spread": {},
              "forecasts": [r for d in docs for r in d.get("forecasts") or []],
              "cheap_cell": [r for d in docs for r in d.get("cheap_cell") or []]}
    if any(d.get("by_law") for d in docs):
        merged["by_law"] = {}
    for d in docs:   # one route = (estimator, T): its worst error over every document
        targets = [(merged, d)]
        if "by_law" in merged:
            laws = d.get("by_law") or {"paper": {"x_c_error": d["x_c_error"], "cross_seed": d["cross_seed"]}}
            targets += [(merged["by_law"].setdefault(law, {}), t) for law, t in laws.items()]
        for into, src in targets:
            for key in ("x_c_error", "cross_seed"):      # what choose() reads (D(t): the rows)
                for est, by_T in src[key].items():
                    for T, v in by_T.items():
                        cur = into.setdefault(key, {}).setdefault(est, {})
                        cur[T] = _max(cur.get(T), v)
        for T, c in d["cost"].items():
            merged["cost"].setdefault(T, {}).update(c)
        for k, v in (d.get("seed_spread") or {}).items():
            merged["seed_spread"][k] = _max(merged["seed_spread"].get(k), v)
    return merged


def _run_forecast(args) -> int:
    from workflow.analysis.forecast_trade import choose

    if not args.run:
        raise UserError("--quantity forecast: give RUN (a run, a reference directory or a forecast.json)")
    from workflow.analysis.predict import check_trade

    docs = [check_trade(_forecast_doc(a), a) for a in args.run]   # every field choose() reads, typed
    for d, a in zip(docs, args.run):
        _check_values(d, a)
    if len(docs) > 1:       # trades of one scene only (their seeds, T or estimators may differ)
        scenes = {a: _scene_of(d, a) for d, a in zip(docs, args.run)}
        if len(set(scenes.values())) > 1:
            raise UserError("--quantity forecast: the trades forecast different scenes ("
                            + ", ".join(f"{a}: {s}" for a, s in scenes.items()) + "); give the trades of one scene")
    merged = docs[0] if len(docs) == 1 else _merge(docs)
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
