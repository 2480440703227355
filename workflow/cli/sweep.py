# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear sweep BASE --vary KEY=v1,v2 [--vary ...] --seeds 1,2 [--shear-s S] [--jobs N]
[--emit-slurm DIR]`: one parameter at a time around the scene BASE (workflow/sweep/).

The sweep's scenes, runs and results live in runs/BASE-sweep/ (its own runs root): scenes/,
one run per point and seed (POINT-sN), logs/, and sweep.json with its figure sweep.png.  The
DEM jobs run one per core with 1 rank each and resume where they stopped; each point is then
analysed (cg, fit, calibrate with every estimator, the early-window field fit) and the scores
summarised over seeds (docs/sensitivity.md).  With --emit-slurm the jobs are written as a SLURM
job array instead of run."""
from __future__ import annotations

import os
import sys
from pathlib import Path

from workflow import layout
from workflow.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("base", metavar="BASE", help="the base scene (name in dem_inputs/scenes or a .toml path)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=v1,v2,...",
                   help="a scene key and its values (section.key or a bare key; a value xF is F times the "
                        "base value); repeat for more parameters, each varied alone")
    p.add_argument("--design", default=None, metavar="KIND:N",
                   help="a multi-parameter design instead of --vary: lhs:N (Latin hypercube) or sobol:N "
                        "(scrambled Sobol', N a power of two) points over the box of the --range keys, all "
                        "varied together (workflow/sweep/design.py); runs into runs/BASE-KINDN-dSEED")
    p.add_argument("--range", action="append", default=[], metavar="KEY=lo:hi[:log]",
                   help="with --design: a scene key and its interval (:log spreads it in its logarithm)")
    p.add_argument("--holdout", type=int, default=0, metavar="M",
                   help="with --design: M more points from an independent Latin hypercube over the same box, "
                        "never fitted on (held out to test the closure)")
    p.add_argument("--design-seed", type=int, default=1, metavar="S",
                   help="the design sampler's seed (default 1): the design is reproducible from its command")
    p.add_argument("--seeds", default="1", metavar="LIST", help="insertion seeds, comma-separated (default 1)")
    p.add_argument("--shear-s", type=float, default=None, metavar="S",
                   help="shear length of every point, s (default: the base scene's)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="DEM jobs at once, 1 rank each (default: the number of cores)")
    p.add_argument("--emit-slurm", metavar="DIR", default=None,
                   help="write the scenes and an sbatch job-array script to DIR instead of running")
    p.add_argument("--dem-only", action="store_true", help="run the DEM jobs, not the analysis")
    p.add_argument("--analyse-only", action="store_true",
                   help="analyse the runs (no DEM job is started); every run must have finished unless --partial")
    p.add_argument("--partial", action="store_true",
                   help="with --analyse-only: summarise the finished runs, listing each point's unfinished seeds")


def parse_seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise UserError(f"--seeds {text!r}: give comma-separated positive integers, e.g. 1,2") from None
    from workflow.dem.scene import MAX_SEED
    if not seeds or any(not 0 < s <= MAX_SEED for s in seeds) or len(set(seeds)) != len(seeds):
        raise UserError(f"--seeds {text!r}: give distinct integers in 1 .. {MAX_SEED}, e.g. 1,2")
    return seeds


def sweep_dir(base_name: str, design=None) -> Path:
    """runs_root()/BASE-sweep, or BASE-KINDN-dSEED for a design (checked inside the runs root)."""
    if design is not None:
        return layout.run_dir(f"{base_name}-{design.tag}-d{design.seed}")
    return layout.run_dir(f"{base_name}-sweep")


def run(args) -> int:
    import dataclasses

    from workflow.atomic import atomic_path
    from workflow.dem.scene import scene_path
    from workflow.sweep import jobs as jb
    from workflow.sweep import points as pt

    from workflow.sweep import design as dz

    design = None
    if args.design is not None:
        if args.vary:
            raise UserError("--design and --vary exclude each other (a design varies its --range keys together)")
        design = dz.parse_design(args.design, args.design_seed)
        ranges = [dz.parse_range(r) for r in args.range]
    elif args.range or args.holdout:
        raise UserError("--range and --holdout go with --design (one-at-a-time values are given with --vary)")
    varies = [pt.parse_vary(v) for v in args.vary]
    seeds = parse_seeds(args.seeds)
    if args.jobs is not None and args.jobs < 1:
        raise UserError(f"--jobs {args.jobs}: must be >= 1")
    n_jobs = args.jobs or os.cpu_count() or 1
    if n_jobs > (os.cpu_count() or 1):
        print(f"wetshear sweep: warning: --jobs {n_jobs} is more than the {os.cpu_count()} cores: the jobs "
              "share cores and each runs slower", file=sys.stderr)
    if args.dem_only and args.analyse_only:
        raise UserError("--dem-only and --analyse-only exclude each other")
    if args.partial and not args.analyse_only:
        raise UserError("--partial goes with --analyse-only (a sweep that runs its DEM finishes every run)")
    if args.emit_slurm is not None and not args.emit_slurm.strip():
        raise UserError("--emit-slurm '': give the folder to write the SLURM script into (nothing was run)")
    if args.emit_slurm is not None and args.analyse_only:
        raise UserError("--emit-slurm and --analyse-only exclude each other (--emit-slurm writes the DEM jobs and "
                        "their scenes; --analyse-only analyses finished runs and writes no scene)")
    if design is not None:
        points = dz.make_design_points(args.base, design, ranges, args.shear_s, holdout=args.holdout)
    else:
        points = pt.make_points(args.base, varies, args.shear_s)
    if not args.analyse_only:       # every run's preflight (workflow/dem/preflight.py) before any starts
        from workflow.dem.preflight import check

        for p in {p.name: p for p in points}.values():
            for seed in seeds:
                try:
                    check(dataclasses.replace(p.scene, seed=seed), 1, runs_root=layout.runs_root())
                except UserError as exc:
                    raise UserError(f"point {p.name} (seed {seed}): {exc}") from None
    base_name = Path(scene_path(args.base)).stem
    out = sweep_dir(base_name, design)
    unique = {p.name: p for p in points}
    job_list = [jb.Job(name, seed, pt.scene_file(out, p)) for seed in seeds for name, p in unique.items()]
    for j in job_list:   # a finished run of another scene (another --shear-s, an edited base) is not reused
        jb.check_same_scene(out, j.run_name, dataclasses.replace(unique[j.point].scene, seed=j.seed, name=j.run_name))
    header = (f"point of `wetshear sweep {base_name}`, written by the sweep (do not edit: the runs are checked "
              "against it)")
    for p in unique.values() if not args.analyse_only else ():   # the analysis reads the runs, not the scenes
        path = pt.scene_file(out, p)
        text = pt.toml_text(p.raw, header)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            with atomic_path(path) as tmp:
                tmp.write_text(text, encoding="utf-8")
    if args.emit_slurm:
        from workflow.sweep.slurm import write_slurm

        script = write_slurm(Path(args.emit_slurm), out, job_list)
        print(f"sweep {base_name}: {len(job_list)} jobs written as a SLURM array: sbatch {script}")
        return 0
    if not args.analyse_only:
        todo = [j for j in job_list if not jb.is_finished(out, j.run_name)]
        print(f"sweep {out.name}: {len(unique)} points x {len(seeds)} seeds = {len(job_list)} runs in {out}; "
              f"{len(todo)} to run, {n_jobs} at once", flush=True)

        def done(res):
            state = "finished" if res.returncode == 0 else f"FAILED (exit {res.returncode}, see logs/)"
            print(f"sweep {base_name}: {res.job.run_name} {state} in {res.wall_s:.0f} s", flush=True)

        results = jb.run_jobs(out, todo, n_jobs, on_done=done)
        failed = [r.job.run_name for r in results if r.returncode != 0]
        if failed:
            print(f"wetshear sweep: error: {len(failed)} DEM runs failed: {', '.join(failed)} "
                  f"(their logs are in {out / 'logs'})", file=sys.stderr)
            return 1
    if args.dem_only:
        return 0
    from workflow.sweep.analyse import analyse_sweep

    path = analyse_sweep(out, base_name, points, seeds, args.shear_s, n_jobs=n_jobs, partial=args.partial,
                         design=None if design is None else {"kind": design.kind, "n": design.n, "seed": design.seed,
                                                             "holdout": args.holdout,
                                                             "ranges": [{"parameter": r.parameter, "lo": r.lo,
                                                                         "hi": r.hi, "log": r.log} for r in ranges]},
                         command="wetshear sweep " + " ".join(sys.argv[2:] if len(sys.argv) > 2 else []))
    print(f"sweep {base_name}: {path} and {path.with_name('sweep.png')}")
    return 0
