# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear dem export SCENE --out DIR` and `wetshear dem adopt DIR NAME` (sub-actions of `dem`).

export: the scene as one plain LIGGGHTS deck in DIR (workflow/dem/export.py); adopt: a folder
in which that deck ran to the end becomes the run runs/NAME (workflow/dem/adopt.py), which the
rest of the pipeline (cg, fit, ..., `make validate SCENE=NAME`) takes like any other run.
"""
from __future__ import annotations

import dataclasses

from workflow import layout


def add_arguments(sub) -> None:
    """Add the two actions to the `dem` sub-parsers ``sub``."""
    p = sub.add_parser("export", help="write the scene as one plain LIGGGHTS deck (in.split_bottom)",
                       description="Write DIR/in.split_bottom (fill, settle, shear and burst in one "
                       "input, write_restart checkpoints, relative paths), the glued-particle file, "
                       "deck.json and a README with the mpirun command.  Run by plain mpirun, the "
                       "deck gives the dumps of `wetshear dem run` on the same rank count.")
    p.add_argument("scene", help="scene name (dem_inputs/scenes/NAME.toml) or path to a .toml file")
    p.add_argument("--out", required=True, metavar="DIR", help="folder to write (created if missing)")
    p.add_argument("--np", type=int, default=1, dest="ranks",
                   help="rank count the README's command names (default 1; any count runs)")
    p.add_argument("--seed", type=int, default=None,
                   help="random seed of the particle insertion (default: the scene's run.seed); "
                   "the deck's scene is then named SCENE-sN, as by `dem run --seed`")
    p.add_argument("--force", action="store_true", help="overwrite the files of an earlier export in DIR")
    a = sub.add_parser("adopt", help="make a folder in which an exported deck ran into the run runs/NAME",
                       description="Check that DIR holds an unedited exported deck that ran to its "
                       "last step, then write runs/NAME/dem/ (dumps hard-linked or copied, "
                       "thermo.txt, run.json, complete.json) so that the pipeline takes it.")
    a.add_argument("folder", metavar="DIR", help="the folder `wetshear dem export` wrote and the deck ran in")
    a.add_argument("name", metavar="NAME", help="run name (the run folder runs/NAME)")
    a.add_argument("--log", metavar="FILE", action="append", dest="logs",
                   help="the deck's LIGGGHTS log (default DIR/log.liggghts); a resumed deck's logs "
                   "one --log each, in the order they were written")
    a.add_argument("--force", action="store_true", help="replace an existing runs/NAME/dem/")


def run(args) -> int:
    from workflow.errors import UserError

    if args.dem_command == "export":
        from workflow.dem.export import export_deck, mpirun_line
        from workflow.dem.scene import load_scene

        scene = load_scene(args.scene)
        if args.seed is not None:
            from workflow.dem.export import check_seed

            check_seed(args.seed, "--seed")        # the check of `dem run --seed` (workflow/cli/dem.py)
            scene = dataclasses.replace(scene, seed=args.seed, name=layout.seed_run_name(scene.name, args.seed))
        files = export_deck(scene, args.out, ranks=args.ranks, force=args.force)
        print(f"wetshear dem export: wrote {len(files)} files into {args.out}; run it there with: "
              f"{mpirun_line(scene, args.ranks)}")
        return 0
    from workflow.dem.adopt import adopt

    run_dir = adopt(args.folder, args.name, logs=args.logs, force=args.force)
    print(f"wetshear dem adopt: {args.folder} is the run {run_dir}")
    return 0
