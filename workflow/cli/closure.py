# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear closure fit [--design FILE ...] [--sweep FILE ...] [--out DIR]` and
`wetshear closure predict SCENE [--closure FILE] [--extrapolate] [--json]`: C_liq*, W(3.6),
W(5.4), the band centre's late liquid and the direction of migration of a material, without a
DEM (workflow/closure/, docs/sensitivity.md "The closure")."""
from __future__ import annotations

import sys
from pathlib import Path

from workflow import layout
from workflow.errors import UserError

DEFAULT_DESIGN = "demo-lhs24-d1"
SHIPPED = layout.ROOT / "validation" / "closure" / "closure.json"
SHIPPED_SWEEP = layout.ROOT / "validation" / "sensitivity" / "sweep.json"


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="action", metavar="fit|predict")
    sub.required = True
    f = sub.add_parser("fit", help="fit the closure over a design's runs and the one-at-a-time sweep")
    f.add_argument("--design", action="append", default=None, metavar="FILE",
                   help=f"a design's sweep.json (default RUNS_ROOT/{DEFAULT_DESIGN}/sweep.json)")
    f.add_argument("--sweep", action="append", default=None, metavar="FILE",
                   help="a one-at-a-time sweep.json around the same base (default validation/sensitivity/sweep.json)")
    f.add_argument("--out", default=None, metavar="DIR", help="output folder (default RUNS_ROOT/closure)")
    q = sub.add_parser("predict", help="a scene's scores from the closure")
    q.add_argument("scene", metavar="SCENE", help="scene name or .toml path")
    q.add_argument("--closure", default=None, metavar="FILE",
                   help="closure.json (default validation/closure/closure.json, else RUNS_ROOT/closure/closure.json)")
    q.add_argument("--extrapolate", action="store_true", help="predict outside the design's box (flagged)")
    q.add_argument("--json", action="store_true")


def closure_file(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    return SHIPPED if SHIPPED.exists() else layout.runs_root() / "closure" / "closure.json"


def run(args) -> int:
    from workflow.atomic import dumps, write_json

    if args.action == "fit":
        from workflow.closure.fit import fit_closure
        from workflow.report.closure_figure import fig_closure

        designs = args.design or [str(layout.run_dir(DEFAULT_DESIGN) / "sweep.json")]
        sweeps = args.sweep if args.sweep is not None else ([str(SHIPPED_SWEEP)] if SHIPPED_SWEEP.exists() else [])
        for f in designs + sweeps:
            if not Path(f).is_file():
                raise UserError(f"{f}: missing (a sweep.json: run the design's sweep with --analyse-only first)")
        out = Path(args.out) if args.out else layout.runs_root() / "closure"
        if out.exists() and not out.is_dir():
            raise UserError(f"--out {out}: exists and is not a folder")
        doc = fit_closure(designs, sweeps)
        doc["command"] = "wetshear closure " + " ".join(sys.argv[2:])
        from workflow.closure.record import seal

        doc = seal({k: v for k, v in doc.items() if k != "sha256"})
        write_json(out / "closure.json", doc)
        fig_closure(doc, out / "closure.png")
        c = doc["targets"].get("C_liq_field", {}).get("loo", {})
        print(f"closure: {len(doc['points'])} points; C_liq* leave-one-out within 2 seed sigma: "
              f"{c.get('fraction_within_2_seed_sigma')}; {out / 'closure.json'}")
        return 0
    from workflow.closure.predict import coordinates, predict
    from workflow.closure.record import read

    path = closure_file(args.closure)
    doc = read(path)
    u, values, warn = coordinates(doc, args.scene, doc["base"], args.extrapolate)
    res = {"scene": args.scene, "closure": str(path), "values": values, "warnings": warn,
           "prediction": predict(doc, u)}
    if args.json:
        print(dumps(res, indent=2))
    else:
        for w in warn:
            print(f"wetshear closure: warning: {w}", file=sys.stderr)
        for k, v in res["prediction"].items():
            if isinstance(v, dict) and v.get("value") is not None:
                lo, hi = v["interval_with_seed"]
                print(f"{k}: {v['value']:.4g} (one run: {lo:.4g} .. {hi:.4g})")
            elif isinstance(v, str):
                print(f"{k}: {v}")
    return 0
