# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear report RUN`: the validation report runs/S/report/index.html + metrics.json + PNGs
(needs the calibration and calibrated continuum runs; the study and variants when present)."""
from __future__ import annotations

from workflow import layout
from workflow.locks import acquire


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--paper", dest="paper", action="store_true", default=None,
                   help="add the 'against the paper' section (default: only for a 60 d_p wide cell)")
    g.add_argument("--no-paper", dest="paper", action="store_false", help="leave that section out")


def run(args) -> int:
    from workflow.cli.run_arg import resolve_run
    from workflow.report.build import build_report

    run_dir = resolve_run(args.run, need=layout.calibrated_file,
                          what="calibrated continuum runs; run `wetshear calibrate RUN` then "
                               "`wetshear continuum RUN`")
    acquire(run_dir, "report")  # one report per run folder (workflow/locks.py)
    out = build_report(run_dir, paper=args.paper)
    print(out)
    print(layout.metrics_file(run_dir))
    return 0
