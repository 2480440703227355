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
SHIPPED_DESIGN = layout.ROOT / "validation" / "closure" / "sweep.json"


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="action", metavar="fit|predict")
    sub.required = True
    f = sub.add_parser("fit", help="fit the closure over a design's runs and the one-at-a-time sweep")
    f.add_argument("--design", action="append", default=None, metavar="FILE",
                   help=f"a design's sweep.json (default the shipped validation/closure/sweep.json, else "
                        f"RUNS_ROOT/{DEFAULT_DESIGN}/sweep.json)")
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


def check_out(out: Path) -> None:
    """--out DIR checked before the fit (minutes of work): a folder, or a path whose nearest
    existing parent is a writable folder (a file there, or a read-only file system, is one line)."""
    import errno
    import os

    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    if (out / "closure.json").is_dir() or (out / "closure.png").is_dir():
        raise UserError(f"--out {out}: its closure.json or closure.png is a folder")
    anc = out
    while not anc.exists():
        if anc.is_symlink():
            raise UserError(f"--out {out}: {anc} is a dangling symbolic link")
        anc = anc.parent
    if not anc.is_dir():
        raise UserError(f"--out {out}: {anc} is a file, not a folder")
    if not os.access(anc, os.W_OK):
        ro = os.statvfs(anc).f_flag & os.ST_RDONLY
        raise UserError(f"--out {out}: {anc} is not writable ({os.strerror(errno.EROFS) if ro else 'permission denied'})")


def write_closure(out: Path, doc: dict) -> None:
    """closure.json and closure.png written together: both or neither (each through its temporary
    file, renamed when both are complete; a full disk is one line and removes both temporaries)."""
    import os

    from workflow.atomic import atomic_path, dumps
    from workflow.cli.laws import remove_made
    from workflow.report import closure_figure

    made = [d for d in (out, *out.parents) if not os.path.lexists(d)]
    try:
        with atomic_path(out / "closure.png") as png, atomic_path(out / "closure.json") as js:
            js.write_text(dumps(doc, indent=2) + "\n", encoding="utf-8")
            closure_figure.fig_closure(doc, png)
    except OSError as exc:      # ENOSPC, EDQUOT, EIO while writing: the temporaries are gone (atomic_path)
        remove_made(made)
        raise UserError(f"--out {out}: cannot write the closure ({exc.strerror or exc}); is the file system full?") from None
    except BaseException:
        remove_made(made)
        raise


def run(args) -> int:
    from workflow.atomic import dumps

    if args.action == "fit":
        from workflow.closure.fit import fit_closure

        designs = args.design or [str(SHIPPED_DESIGN if SHIPPED_DESIGN.exists()
                                      else layout.run_dir(DEFAULT_DESIGN) / "sweep.json")]
        sweeps = args.sweep if args.sweep is not None else ([str(SHIPPED_SWEEP)] if SHIPPED_SWEEP.exists() else [])
        out = Path(args.out) if args.out else layout.runs_root() / "closure"
        try:
            check_out(out)
        except OSError as exc:               # a name too long, a loop of links
            raise UserError(f"--out {layout.short(out)}: not a usable folder ({exc.strerror or exc})") from None
        from workflow.closure.data import table

        table([Path(f) for f in designs], [Path(f) for f in sweeps])      # every input checked before the fit
        doc = fit_closure(designs, sweeps)
        doc["command"] = "wetshear closure " + " ".join(sys.argv[2:])
        from workflow.closure.record import seal

        doc = seal({k: v for k, v in doc.items() if k != "sha256"})
        write_closure(out, doc)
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
