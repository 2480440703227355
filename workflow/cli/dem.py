# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear dem run SCENE [--np N] [--resume] [--force]`: a split-bottom scene on LIGGGHTS
(and `dem export` / `dem adopt`: one plain deck of a scene, workflow/cli/dem_deck.py)."""
from __future__ import annotations

import dataclasses
import signal
import sys

from workflow import layout
from workflow.errors import UserError


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="dem_command", metavar="ACTION", required=True)
    p = sub.add_parser("run", help="validate, render and run a scene (runs/SCENE/dem/)",
                       description="Validate the scene, render the LIGGGHTS input into "
                       "runs/SCENE/dem/ and run it with mpirun, chunk by chunk (a checkpoint "
                       "after each chunk).")
    p.add_argument("scene", help="scene name (dem_inputs/scenes/NAME.toml) or path to a .toml file")
    from workflow.dem.ranks import parse_ranks
    p.add_argument("--np", type=parse_ranks, default="auto", dest="ranks", metavar="N|auto",
                   help="MPI ranks (default auto: the cores this process may use minus the 1-minute "
                   "load average, at least 1; the choice is printed)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true",
                   help="continue an interrupted run from its last complete checkpoint")
    g.add_argument("--force", action="store_true",
                   help="delete this scene's DEM outputs (even a finished run) and start over")
    p.add_argument("--seed", type=int, default=None,
                   help="random seed of the particle insertion (default: the scene's run.seed); "
                   "the run goes to runs/SCENE-sN/ so that seed ensembles sit side by side")
    p.add_argument("--check", action="store_true",
                   help="only validate the scene and print its derived values (no run)")
    from workflow.cli import dem_deck      # dem export SCENE --out DIR, dem adopt DIR NAME
    dem_deck.add_arguments(sub)


def run(args) -> int:
    if args.dem_command != "run":
        from workflow.cli import dem_deck
        return dem_deck.run(args)
    from workflow.dem.runner import DemRunError, run_scene
    from workflow.dem.scene import load_scene

    # SIGTERM -> SystemExit, so the runner stops mpirun and its ranks on the way out
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    scene = load_scene(args.scene)
    if args.seed is not None:
        from workflow.dem.scene import MAX_SEED
        if not 0 < args.seed <= MAX_SEED:
            raise UserError(f"--seed {args.seed}: must be an integer in 1 .. {MAX_SEED} (larger seeds would share "
                            "a smaller one's insertion random streams)")
        scene = dataclasses.replace(scene, seed=args.seed, name=layout.seed_run_name(scene.name, args.seed))
    if args.ranks == "auto":      # the cores free of load (workflow/dem/ranks.py)
        from workflow.dem.ranks import auto_ranks
        args.ranks, why = auto_ranks()
        print(f"dem {scene.name}: --np auto: {why} (give --np N to choose)", flush=True)
    if args.check:  # the checks every run makes before its folder is written (workflow/dem/preflight.py)
        from workflow.dem.preflight import check

        if args.ranks < 1:
            raise UserError(f"--np {args.ranks}: the number of MPI ranks must be >= 1")
        run_dir = layout.run_dir(scene.name)
        est, warnings = check(scene, args.ranks, runs_root=layout.runs_root())
        print(f"{scene.name}: {scene.n_free} free particles, t_c = {scene.collision_time_s:.4g} s, "
              f"dt = {scene.timestep_s:.4g} s, steps: dump {scene.dump_steps}, "
              f"checkpoint {scene.checkpoint_steps}; run folder {run_dir}")
        print(f"{scene.name}: {est.line()}")
        for w in warnings:
            print(f"wetshear dem: warning: {w}", file=sys.stderr)
        return 0
    try:
        run_scene(scene, ranks=args.ranks, resume=args.resume, force=args.force)
    except DemRunError as exc:
        print(f"wetshear dem: error: {exc}", file=sys.stderr)
        return 1
    return 0
