# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear render RUN`: a picture of one DEM snapshot (PNG), or with --movie the shear as a GIF/MP4,
rendered headless with OVITO (optional extra: `make viz` or `pip install .[viz]`).

Particles coloured by v_y, liquid bridges as bonds (width and colour from their volume), glued
wall particles grey; workflow/report/render_dem.py says exactly what is drawn.
"""
from __future__ import annotations

import sys
from pathlib import Path

from workflow import layout
from workflow.errors import UserError


def add_arguments(p):
    p.add_argument("run", metavar="RUN", help="run directory (runs/SCENE) or scene name")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="render the main dump nearest to T seconds since shear start (default: the last)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="output file (default RUN/report/dem_<step>.png, or RUN/report/dem_shear.gif "
                        "with --movie; a movie may end in .gif or .mp4)")
    p.add_argument("--movie", action="store_true", help="render all main dumps (see --stride) as a movie")
    p.add_argument("--stride", type=int, default=1, metavar="N", help="with --movie: every N-th dump (default 1)")
    p.add_argument("--fps", type=int, default=6, help="with --movie: frames per second (default 6)")
    p.add_argument("--ao", action="store_true",
                   help="ambient occlusion: softer depth cues at several times the render time")


def _check(args) -> None:
    """The arguments on their own (before any file is read): a UserError naming the bad one."""
    if args.fps < 1:
        raise UserError(f"--fps: must be >= 1, got {args.fps}")
    if args.movie:
        if args.time is not None:
            raise UserError("--time: not with --movie (a movie shows every --stride-th dump)")
        if args.stride < 1:
            raise UserError(f"--stride: must be >= 1, got {args.stride}")
        if args.out is not None and args.out.suffix.lower() not in (".gif", ".mp4"):
            raise UserError(f"--out {args.out}: a movie is written as .gif or .mp4")
    elif args.out is not None and args.out.suffix.lower() != ".png":
        raise UserError(f"--out {args.out}: a snapshot is written as .png (use --movie for .gif/.mp4)")


def run(args) -> int:
    from workflow.cli.run_arg import resolve_run
    from workflow.report import render_dem

    reason = render_dem.ovito_missing_reason()
    if reason:                       # before anything else: one line, exit 2
        print(f"wetshear render: error: {reason}", file=sys.stderr)
        return 2
    _check(args)
    run_dir = resolve_run(args.run, need=layout.run_json,
                          what="a DEM run; run `wetshear dem run SCENE`")
    if args.out is None:  # into the run's report/: one writer at a time (workflow/locks.py)
        from workflow.locks import acquire
        acquire(run_dir, "report")
    if args.movie:
        out = args.out or layout.report_dir(run_dir) / "dem_shear.gif"

        def progress(k, n):
            print(f"\rrender: frame {k}/{n}", end="", file=sys.stderr, flush=True)

        out, n, wall = render_dem.render_movie(run_dir, out, stride=args.stride, fps=args.fps,
                                               progress=progress, ao=args.ao)
        print(file=sys.stderr)
        print(f"{out}  ({n} frames, {wall:.1f} s)")
        return 0
    if args.out is None:
        dumps = render_dem.main_dumps(run_dir)
        args.out = layout.report_dir(run_dir) / f"dem_{render_dem.nearest_dump(dumps, args.time).step}.png"
    out, dump, wall = render_dem.render_png(run_dir, args.out, t_s=args.time, ao=args.ao)
    print(f"{out}  (step {dump.step}, t = {dump.t_s:.2f} s of shear, {wall:.1f} s)")
    return 0
