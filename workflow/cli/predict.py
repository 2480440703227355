"""`wetshear predict --tolerance P --quantity x_c|phi|profile [RUN | --study FILE]`:
the cheapest tier of a measured speed-accuracy study whose error is within P."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from workflow.errors import UserError


def add_arguments(p):
    p.add_argument("run", nargs="?", metavar="RUN", help="run directory or scene name with a study "
                   "(continuum/study.json)")
    p.add_argument("--study", help="a study.json file instead of RUN")
    p.add_argument("--tolerance", type=float, required=True, help="largest acceptable relative error (e.g. 0.05)")
    p.add_argument("--quantity", default="x_c", choices=("x_c", "phi", "profile"), help="error measure")
    p.add_argument("--against", default="reference", choices=("reference", "dem"),
                   help="error against the finest continuum reference (default) or the DEM")
    p.add_argument("--json", action="store_true", help="print the decision as JSON")


def run(args) -> int:
    from workflow.analysis.predict import predict

    if args.study:
        path = Path(args.study)
    elif args.run:
        from workflow.cli.run_arg import resolve_run
        from workflow.analysis.study import study_file
        path = study_file(resolve_run(args.run, need=None))
    else:
        raise UserError("give RUN or --study FILE")
    if not path.exists():
        raise UserError(f"{path}: missing (speed-accuracy study); run `wetshear study RUN` first")
    try:
        study = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise UserError(f"{path}: not valid JSON ({exc})") from None
    out = predict(study, args.tolerance, args.quantity, args.against)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        print(out["tier"] if out["tier"] else "none")
        print(out["reason"])
    return 0 if out["tier"] else 1
