# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear export RUN DEST`: ship a finished run's reference data (workflow/reference/export.py):
float32 compressed fields, fit, calibration, metrics, DEM records, timings, report figures,
README.md and export.json, after checking that the float32 fields reproduce the fit and the
calibration."""
from __future__ import annotations

from workflow import layout


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name, reported")
    p.add_argument("dest", metavar="DEST", help="output directory (validation/SCENE)")
    p.add_argument("--force", action="store_true", help="replace DEST if it exists")
    p.add_argument("--limit-mb", type=float, default=20.0, help="fail if DEST would exceed this (default 20 MB)")
    p.add_argument("--pipeline-command", metavar="CMD",
                   help="the command that made the run, for README.md (default: make validate SCENE=...)")
    p.add_argument("--note", metavar="TEXT", help="a line for README.md's 'How it was made' (e.g. why a flag was set)")
    p.add_argument("--no-check", action="store_true", help="skip re-deriving fit and calibration from the "
                   "float32 fields (the check is on by default)")


def run(args) -> int:
    from workflow.cli.run_arg import resolve_run
    from workflow.errors import UserError
    from workflow.reference.export import export_run

    if not args.limit_mb > 0:
        raise UserError(f"--limit-mb must be > 0, got {args.limit_mb}")
    run_dir = resolve_run(args.run, need=lambda r: layout.report_dir(r) / "metrics.json",
                          what="the run's report; run `make validate SCENE=...` first")
    m = export_run(run_dir, args.dest, limit_bytes=int(args.limit_mb * 1e6), force=args.force,
                   pipeline_command=args.pipeline_command, check=not args.no_check, note=args.note)
    worst = max((v["rel_diff"] or 0.0 for v in m["float32_check"].values()), default=None)
    print(f"wetshear export: wrote {args.dest}: {len(m['files'])} files, {m['total_bytes'] / 1e6:.3g} MB "
          f"(fields {m['fields']['bytes_out'] / 1e6:.3g} MB from {m['fields']['bytes_in'] / 1e6:.3g} MB), "
          + (f"float32 check: largest relative difference {worst:.2g}, " if worst is not None else "")
          + f"{m['wall_s']:.3g} s")
    return 0
