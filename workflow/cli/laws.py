# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear laws RUN [RUN ...] --calibrate-until T [--laws LIST]`: which transport law the runs
require (workflow.analysis.law_trial): every law fitted on the whole run and on the first T s,
scored on held-out windows, own seed and cross seed, in x_c and the band-centre liquid D(t), and
the simplest law within the tolerances selected.  Writes laws/laws.json into the first run's
folder (RUN: a run directory, a scene name or a shipped reference directory)."""
from __future__ import annotations

import contextlib
import sys

from workflow import layout
from workflow.errors import UserError


def add_arguments(p) -> None:
    from continuum import laws

    p.add_argument("runs", nargs="+", metavar="RUN", help="runs of one material (seeds); the record goes into the first")
    p.add_argument("--calibrate-until", type=float, required=True, metavar="T",
                   help="seconds of shear the short calibrations use (the forecasts' held-out windows follow)")
    p.add_argument("--laws", default=",".join(laws.LAWS), metavar="LIST",
                   help=f"laws to try, simplest first (default: every law, {', '.join(laws.LAWS)})")
    p.add_argument("--bootstrap", type=int, default=100, help="bootstrap samples of each fit (default 100)")
    p.add_argument("--json", action="store_true", help="print the selection as JSON")


def run(args) -> int:
    from continuum import laws
    from workflow.analysis.law_trial import TrialRun, trial
    from workflow.atomic import dumps, write_json
    from workflow.cli.forecast import open_run, same_cell
    from workflow.locks import acquire

    names = [n.strip() for n in args.laws.split(",") if n.strip()]
    if not names:
        raise UserError(f"--laws {args.laws!r}: give one or more laws ({', '.join(laws.LAWS)})")
    for n in names:
        try:
            law = laws.get(n)
        except laws.LawError as exc:
            raise UserError(f"--laws: {exc}") from None
        if law.needs:
            pass                                     # measured from each run (law_data)
    if len(set(names)) != len(names):
        raise UserError(f"--laws {args.laws!r}: a law is given twice")
    if not (args.calibrate_until > 0):
        raise UserError(f"--calibrate-until {args.calibrate_until:g}: must be > 0 (seconds of shear)")
    if not 0 <= args.bootstrap <= 10000:
        raise UserError(f"--bootstrap {args.bootstrap}: must be 0 .. 10000")
    with contextlib.ExitStack() as stack:
        opened = [open_run(a, stack) for a in args.runs]
        if len({o[1] for o in opened}) != len(opened):
            raise UserError("laws: a run is given twice")
        for o in opened[1:]:
            same_cell(opened[0][0], o[0])
        out_run = opened[0][2]
        layout.check_inside(out_run)
        acquire(out_run, "laws")
        rec = trial([TrialRun(o[0], o[1]) for o in opened], float(args.calibrate_until), names,
                    n_boot=args.bootstrap, log=lambda m: print(m, file=sys.stderr, flush=True))
        rec["command"] = "wetshear laws " + " ".join(sys.argv[2:])
        out = layout.laws_file(out_run)
        write_json(out, rec)
    if args.json:
        print(dumps(rec["selection"], indent=2))
    else:
        print(f"wetshear laws: {rec['selection']['reason']}")
        print(out)
    return 0
