# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear reference-report [SCENE]`: rebuild a scene's report and metrics from its shipped
reference data (validation/SCENE, no DEM) into runs/SCENE/report/ (workflow/reference/rebuild.py)."""
from __future__ import annotations

from pathlib import Path

from workflow import layout


def add_arguments(p):
    p.add_argument("scene", nargs="?", default="paper72", help="scene name (default paper72)")
    p.add_argument("--from", dest="source", metavar="DIR", help="shipped directory (default validation/SCENE)")
    p.add_argument("--out", metavar="RUN_DIR", help="run directory whose report/ is written (default runs/SCENE)")
    p.add_argument("--no-study", action="store_true", help="leave the speed-accuracy study out")
    p.add_argument("--no-variants", action="store_true", help="leave the beyond-the-paper variants out")


def run(args) -> int:
    from workflow.errors import UserError
    from workflow.reference.rebuild import rebuild_report

    src = Path(args.source) if args.source else layout.validation_dir(args.scene)
    if not src.is_dir():
        raise UserError(f"{src}: no shipped reference data of scene {args.scene!r}")
    from workflow.reference.verify import verify
    verify(src)             # checksums first: nothing is written for a changed or damaged copy
    out = Path(args.out) if args.out else layout.run_dir(args.scene)
    from workflow.locks import acquire
    acquire(out, "report")  # one report per run folder (workflow/locks.py)
    r = rebuild_report(src, out, study=not args.no_study, variants=not args.no_variants)
    print(f"wetshear reference-report: {r['index']} in {r['wall_s']['total']:.3g} s ("
          + ", ".join(f"{k} {v:.3g} s" for k, v in r["wall_s"].items() if k != "total") + ")")
    print(r["metrics"])
    return 0
