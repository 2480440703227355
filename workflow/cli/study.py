# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear study RUN`: cost and error of every modelling tier on a calibrated run
(continuum/study.json; needs calibrate/calibration.json)."""
from __future__ import annotations

from pathlib import Path

from workflow import layout
from workflow.atomic import write_json
from workflow.errors import UserError
from workflow.locks import acquire


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")
    p.add_argument("--quick", action="store_true", help="coarse grids only (for tests; seconds)")
    p.add_argument("--dem-runs", default="", help="comma-separated further DEM runs (dirs or scene names) of "
                   "the scene at other sizes (e.g. L_y), scored as DEM tiers")
    p.add_argument("--dem-settings", metavar="FILE", help="a dem_settings.json (`wetshear dem-settings`): the "
                   "DEM settings' cost and error go into study.json and the report, and `wetshear predict RUN "
                   "--quantity C_liq` chooses among them")
    p.add_argument("--max-paper-steps", type=int, default=40000,
                   help="skip paper-scheme tiers needing more time steps (default 40000)")


#: the most time steps a paper-scheme tier may take: --max-paper-steps is the study's time bound (the
#: paper scheme costs ~20 ns per cell and step, 587 s for 720,000 steps at 400 x 100 in the measured costs
#: of docs/continuum.md, so the study's largest paper tier, 100 x 25, takes ~9 min for 1e7 steps)
MAX_PAPER_STEPS = 10_000_000


def run(args) -> int:
    from workflow.cli.run_arg import resolve_run
    from workflow.analysis.study import run_study

    if not 0 <= args.max_paper_steps <= MAX_PAPER_STEPS:
        raise UserError(f"--max-paper-steps must lie in 0 .. {MAX_PAPER_STEPS:,}, got {args.max_paper_steps} "
                        "(a paper-scheme tier of more steps runs for hours; the fast-scheme tiers agree with it, "
                        "docs/continuum.md)")
    dem_settings = None
    if args.dem_settings:                 # checked before the study's solver runs start
        from workflow.analysis.dem_settings import summary_for_study
        dem_settings = summary_for_study(args.dem_settings)
    run_dir = resolve_run(args.run, need=layout.calibration_file, what="calibration; run `wetshear calibrate RUN`")
    acquire(run_dir, "study")  # one study per run folder (workflow/locks.py)
    others = [resolve_run(r, what="a complete DEM run; run `wetshear cg` and `wetshear fit` on it too")
              for r in args.dem_runs.split(",") if r.strip()]
    seen = {Path(run_dir).resolve(): "RUN"}
    for o in others:    # a DEM tier scored against itself, or twice, is no comparison
        real = Path(o).resolve()
        if real in seen:
            raise UserError(f"--dem-runs: {o} is {seen[real]} again ({real}); give other runs of the scene")
        seen[real] = str(o)
    for o in others:
        for need in (layout.cg_file(o), layout.fit_file(o)):
            if not need.exists():
                raise UserError(f"{need}: missing; run `wetshear cg {o}` and `wetshear fit {o}` first")
    st = run_study(run_dir, quick=args.quick, max_paper_steps=args.max_paper_steps, dem_runs=others)
    if dem_settings is not None:
        st["dem_settings"] = dem_settings
    write_json(layout.study_file(run_dir), st)
    print(f"{'tier':32s} {'wall_s':>9s} {'x_c/ref':>9s} {'x_c/DEM':>9s} {'prof/ref':>9s} {'prof/DEM':>9s}")
    for t in st["tiers"]:
        print(f"{t['tier']:32s} {t['wall_s']:9.3g} {t['error_ref']['x_c']:9.3g} {t['error_dem']['x_c']:9.3g} "
              f"{t['error_ref']['profile']:9.3g} {t['error_dem']['profile']:9.3g}")
    for s in st["skipped"]:
        print(f"skipped {s['tier']}: {s['reason']}")
    if dem_settings is not None and "C_liq" in dem_settings.get("scores", []):
        from workflow.analysis.dem_settings import choose
        c = choose(dem_settings, 0.1, "C_liq")
        print(f"DEM settings ({args.dem_settings}): at C_liq tolerance 0.1: {c['setting'] or 'none'}; {c['reason']}")
    print(layout.study_file(run_dir))
    return 0
