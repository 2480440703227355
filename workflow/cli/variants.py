# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear variants RUN`: calibrate and score the beyond-the-paper variants (C_liq(depth),
gravity flux) against the DEM run (continuum/variants.json; needs calibrate/calibration.json).
Default off: the report's main comparison always uses the baseline (docs/workflow.md)."""
from __future__ import annotations

import json

from workflow import layout
from workflow.locks import acquire


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")


def run(args) -> int:
    from workflow.analysis.variants import write_variants
    from workflow.cli.run_arg import resolve_run

    run_dir = resolve_run(args.run, need=layout.calibration_file, what="calibration; run `wetshear calibrate RUN`")
    acquire(run_dir, "variants")  # one variants stage per run folder (workflow/locks.py)
    out = write_variants(run_dir)
    print(json.loads(out.read_text())["note"])
    print(out)
    return 0
