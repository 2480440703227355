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
    from workflow.analysis.grounds import check_inputs, grounds
    from workflow.atomic import dumps, write_json
    from workflow.cli.laws import stage_folder
    from workflow.cli.run_arg import resolve_run
    from workflow.errors import UserError
    from workflow.reference.verify import looks_like_reference

    run_dir = resolve_run(args.run, need=None)
    if looks_like_reference(run_dir):
        raise UserError(f"{layout.short(run_dir)}: a shipped reference directory holds no DEM dumps; the grounds "
                        "are measured from a run's dem/dumps (give the run folder)")
    run_dir = resolve_run(str(run_dir), need=layout.fit_file, what="W(z) fit; run `wetshear fit RUN`")
    check_inputs(run_dir)                   # the dumps and run.json, before the lock makes laws/
    with stage_folder(run_dir, "laws"):
        rec = grounds(run_dir)
        out = layout.laws_dir(run_dir) / "grounds.json"
        write_json(out, rec)
    if args.json:
        print(dumps(rec, indent=2))
    else:
        q = rec["quarters"]

        def g(v, spec=".3g"):
            return "n/a" if v is None else format(v, spec)
        print(f"grounds {run_dir.name}: rupture rate per unit strain (dump interval) {g(q[0]['nu'])} +- "
              f"{g(q[0]['nu_err'], '.2g')} in the first quarter, {g(q[-1]['nu'])} +- {g(q[-1]['nu_err'], '.2g')} in the "
              f"last; k = D_self/(gdot d_p^2) {g(q[-1]['k_centre'])} in the band centre")
        print(out)
    return 0
