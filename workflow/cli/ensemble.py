# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear ensemble SCENE --seeds 1,2,3`: aggregate the calibrations of the seed runs
runs/SCENE-sN (each calibrated by `wetshear calibrate`) into runs/SCENE-ensemble/ensemble.json:
per estimator the mean, standard error and spread over seeds beside the per-run fit errors
(workflow.analysis.ensemble).  Each seed counts once: two runs of one seed (tiny and tiny-s1 of a
scene whose seed is 1) are refused (analysis.ensemble.check_distinct_seeds)."""
from __future__ import annotations

from workflow import layout
from workflow.atomic import write_json
from workflow.errors import UserError


def add_arguments(p):
    p.add_argument("scene", metavar="SCENE", help="scene name; the seed runs are runs/SCENE-sN")
    p.add_argument("--seeds", required=True, metavar="LIST", help="comma-separated seeds, e.g. 1,2,3")
    p.add_argument("--extra", default="", metavar="RUNS",
                   help="further calibrated run names to include (e.g. the scene's default-seed run)")


def run(args) -> int:
    from workflow.analysis.ensemble import NAMES, aggregate, spread_text
    from workflow.records import CalibrationRecord

    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    except ValueError:
        raise UserError(f"--seeds {args.seeds!r}: give comma-separated integers, e.g. 1,2,3") from None
    if not seeds:
        raise UserError("--seeds: no seed given")
    if any(s <= 0 for s in seeds):
        raise UserError(f"--seeds {args.seeds!r}: seeds are positive integers")
    layout.check_name(args.scene)
    names = [layout.seed_run_name(args.scene, s) for s in seeds] + [r.strip() for r in args.extra.split(",") if r.strip()]
    seen = {}
    for name in names:       # one run counted once, however it is named (a seed twice, --extra a seed run)
        real = layout.run_dir(name).resolve()
        if real in seen:
            raise UserError(f"run {name} is {seen[real]} again ({real}): an ensemble counts each run once")
        seen[real] = name
    from workflow.analysis.ensemble import check_distinct_seeds, run_seed

    named = {layout.seed_run_name(args.scene, s): s for s in seeds}
    check_distinct_seeds({name: run_seed(layout.run_dir(name), name, named.get(name)) for name in names})
    cals = {}
    for name in names:
        path = layout.calibration_file(layout.run_dir(name))
        if not path.is_file():
            raise UserError(f"{path}: missing; run `wetshear calibrate {name}` first")
        cals[name] = CalibrationRecord.from_json(path).to_json()
    ens = aggregate(cals)
    out = layout.check_inside(layout.ensemble_file(args.scene).parent) / "ensemble.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, ens)
    for n in NAMES:
        if n in ens["estimators"]:
            e = ens["estimators"][n]
            print(f"  {n:6s} C_liq* = {spread_text(ens, n)}; min {e['min']:.3g}, max {e['max']:.3g}; "
                  f"mean fit error {e['mean_fit_err']:.2g}")
    print(out)
    return 0
