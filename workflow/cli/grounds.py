# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear grounds RUN [--json]`: what grounds the transport laws, measured from the run's dumps
over the shear (workflow.analysis.grounds): the rupture rate per unit strain, the grains'
self-diffusion against the local shear rate, the band centre's solid fraction; laws/grounds.json."""
from __future__ import annotations

from workflow import layout


def add_arguments(p) -> None:
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name, its cg and fit done")
    p.add_argument("--json", action="store_true", help="print the record as JSON")


def run(args) -> int:
    from workflow.analysis.grounds import grounds
    from workflow.atomic import dumps, write_json
    from workflow.cli.run_arg import resolve_run
    from workflow.locks import acquire

    run_dir = resolve_run(args.run, need=layout.fit_file, what="W(z) fit; run `wetshear fit RUN`")
    acquire(run_dir, "laws")
    rec = grounds(run_dir)
    out = layout.laws_dir(run_dir) / "grounds.json"
    write_json(out, rec)
    if args.json:
        print(dumps(rec, indent=2))
    else:
        q = rec["quarters"]
        print(f"grounds {run_dir.name}: rupture rate per unit strain (dump interval) {q[0]['nu']:.3g} +- {q[0]['nu_err']:.2g} "
              f"in the first quarter, {q[-1]['nu']:.3g} +- {q[-1]['nu_err']:.2g} in the last; k = D_self/(gdot d_p^2) "
              f"{q[-1]['k_centre'] if q[-1]['k_centre'] is not None else float('nan'):.3g} in the band centre")
        print(out)
    return 0
