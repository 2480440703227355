# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear forecast-trade RUN [RUN ...] --T LIST [--estimators LIST] [--cheap RUN,...]`: the
forecast error against the length of the calibration run, over the seed runs of one scene
(workflow.analysis.forecast_trade); writes forecast.json and its figure (default: the first
RUN's forecast/ folder)."""
from __future__ import annotations

import contextlib
import math
from pathlib import Path

from workflow import layout
from workflow.analysis.forecast import ESTIMATORS
from workflow.atomic import write_json
from workflow.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("runs", nargs="+", metavar="RUN", help="the seed runs of one scene (run directories, scene names "
                   "or shipped reference directories)")
    p.add_argument("--T", dest="T", required=True, metavar="LIST",
                   help="calibration lengths, s of shear, comma-separated (those that do not fit a run are listed "
                        "as skipped)")
    p.add_argument("--estimators", default="field", metavar="LIST",
                   help=f"comma-separated among {', '.join(ESTIMATORS)} (default field)")
    p.add_argument("--cheap", default="", metavar="RUN,...",
                   help="whole runs of a cheaper cell of the same particles and shear, as calibrations too")
    p.add_argument("--laws", default="paper", metavar="LIST",
                   help="transport laws of every calibration, paper first (default paper; e.g. paper,immobile,aging): "
                        "the law axis of the trade, each law's other parameters fitted on the same windows")
    p.add_argument("--bootstrap", type=int, default=100, help="bootstrap samples of each C_liq error (default 100)")
    p.add_argument("--no-band-check", action="store_true",
                   help="skip the field forecasts with the whole-run W(z) (what the later windows add)")
    p.add_argument("--out", metavar="FILE.json", help="forecast.json to write (default: RUN1/forecast/forecast.json)")
    p.add_argument("--figure", metavar="FILE.png", help="figure to write (default: beside --out, forecast.png)")


def parse_list(text: str, what: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{what} {text!r}: give comma-separated numbers, e.g. 10,20,40") from None
    if not vals or any(not (v > 0) or not math.isfinite(v) for v in vals):
        raise UserError(f"{what} {text!r}: give positive finite numbers (s of shear)")
    return sorted(set(vals))


def run(args) -> int:
    from workflow.analysis.forecast_trade import trade
    from workflow.records import RunRecord
    from workflow.cli.forecast import open_run, same_cell
    from workflow.locks import acquire
    from workflow.report.forecast_figure import fig_forecast

    Ts = parse_list(args.T, "--T")
    ests = [e.strip() for e in args.estimators.split(",") if e.strip()]
    bad = [e for e in ests if e not in ESTIMATORS]
    if bad or not ests:
        raise UserError(f"--estimators {args.estimators!r}: unknown {', '.join(bad) or 'empty list'} "
                        f"(known: {', '.join(ESTIMATORS)})")
    if args.bootstrap < 0:
        raise UserError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    from workflow.memory import require_bootstrap

    require_bootstrap(args.bootstrap, 1000)     # before any calibration (an upper bound of the windows)
    with contextlib.ExitStack() as stack:
        def opened(arg):
            run_dir, name, out_run = open_run(arg, stack)
            seed = RunRecord.from_json(layout.run_json(run_dir)).seed
            return run_dir, name, seed, out_run
        targets = [opened(a) for a in args.runs]
        names = [t[1] for t in targets]
        if len(set(names)) != len(names):
            raise UserError(f"forecast-trade: a run is given twice ({', '.join(names)})")
        cheap = [opened(a.strip()) for a in args.cheap.split(",") if a.strip()]
        seen = {}                 # a run once: a cheap cell that is a target would be scored in-sample
        for t, role in [(t, "RUN") for t in targets] + [(c, "--cheap") for c in cheap]:
            for key in (t[1], t[0].resolve(), t[3].resolve()):
                if key in seen and seen[key] != (t, role):
                    first = seen[key]
                    raise UserError(f"forecast-trade: --cheap {t[1]} is {'the target' if first[1] == 'RUN' else 'given'} "
                                    f"{first[0][1]} again: a cheap cell forecasts the targets out of sample, "
                                    "so it is another run than every RUN and given once")
                seen.setdefault(key, (t, role))
        for t in targets[1:] + cheap:
            same_cell(targets[0][0], t[0])
        out = Path(args.out) if args.out else layout.forecast_trade_file(targets[0][3])
        from continuum import laws as law_registry

        law_list = tuple(n.strip() for n in args.laws.split(",") if n.strip())
        try:
            for n in law_list:
                law_registry.get(n)
        except law_registry.LawError as exc:
            raise UserError(f"--laws: {exc}") from None
        over_run = [n for n in law_list if law_registry.get(n).data_over_run]
        if over_run:
            raise UserError(f"--laws: {over_run[0]} follows data measured over the whole run; a forecast from "
                            "the first T s would see the windows it is scored on")
        if not law_list or law_list[0] != "paper" or len(set(law_list)) != len(law_list):
            raise UserError(f"--laws {args.laws!r}: distinct laws, paper first (e.g. paper,immobile)")
        fig = Path(args.figure) if args.figure else out.with_suffix(".png")
        if not args.out:
            acquire(targets[0][3], "forecast")
        doc = trade([(r, n, s) for r, n, s, _ in targets], Ts, ests, cheap=[(r, n, s) for r, n, s, _ in cheap],
                    n_boot=args.bootstrap, band_check=not args.no_band_check, laws=law_list)
        doc["command"] = "wetshear forecast-trade " + " ".join(args.runs) + f" --T {args.T} --estimators {args.estimators}" \
            + (f" --cheap {args.cheap}" if args.cheap else "") + (f" --laws {args.laws}" if len(law_list) > 1 else "")
        write_json(out, doc)
        fig_forecast(doc, fig)
        ref = out.resolve().parent
        if (ref / "export.json").exists() or ref.parent == (layout.ROOT / "validation").resolve():
            # shipped: the files join the directory's manifest (workflow.reference.verify)
            from workflow.reference.verify import add_files
            names = [str(q.resolve().relative_to(ref)) for q in (out, fig) if q.resolve().is_relative_to(ref)]
            add_files(ref, names, scene=ref.name)
    print(f"wetshear forecast-trade: {len(doc['forecasts'])} forecasts in {doc['wall_s']:.3g} s; {doc['choice']['reason']}")
    print(out)
    print(fig)
    return 0
