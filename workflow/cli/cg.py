# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear cg`: coarse-grain LIGGGHTS dumps into an HDF5 field file (+ XDMF).

    wetshear cg --atoms GLOB [--bridges GLOB] --out FILE.h5 [--width W] [--grid NX,NZ]
                [--window N] [--half] ...
    wetshear cg RUN_DIR        (a wetshear run: dumps, dt and output path from its layout)
    mpirun -np N wetshear cg ...   (windows spread over the ranks; identical results)
"""
from __future__ import annotations

import os
import sys

from workflow.atomic import dumps
from workflow.cli.args import output_file, pair
from workflow.errors import UserError, user_errors
from workflow.records import CompletionRecord, RunRecord


def add_arguments(p) -> None:
    p.add_argument("run", nargs="?", metavar="RUN_DIR",
                   help="a wetshear run directory or scene name (instead of --atoms/--bridges/--out)")
    p.add_argument("--atoms", metavar="GLOB", help="per-atom `dump custom` files (plain or .gz)")
    p.add_argument("--bridges", metavar="GLOB", help="per-bridge `dump local` files (pair/gran/local)")
    p.add_argument("--out", metavar="FILE.h5", help="output HDF5 file (an XDMF file is written beside it)")
    p.add_argument("--width", type=float, metavar="W",
                   help="kernel standard deviation in the dump's length unit (default: one mean diameter)")
    p.add_argument("--grid", default="400,100", metavar="NX,NZ", help="cells in x and z (default 400,100)")
    p.add_argument("--window", type=int, default=5, metavar="N", help="snapshots per time window (default 5)")
    p.add_argument("--half", action="store_true",
                   help="grid over the half cell x >= x_mid, the other half folded on it (v_y -> -v_y)")
    p.add_argument("--xlim", metavar="LO,HI", help="x range of the grid (default: the dump's box)")
    p.add_argument("--zlim", metavar="LO,HI", help="z range of the grid (default: the dump's box)")
    p.add_argument("--dt", type=float, help="time per timestep, so that t is in seconds (default: t in timesteps)")
    p.add_argument("--types", metavar="T1,T2", help="atom types to include (default: all)")
    p.add_argument("--n-gl", type=int, default=3, help="Gauss-Legendre points per bridge (default 3)")
    p.add_argument("--wall", default="mirror", help="kernel at non-periodic grid edges: mirror (default: "
                   "reflected back in) or renormalise (per point over its in-domain cells)")
    p.add_argument("--film-column", default="f_liquidFilmVolume", help="per-atom film volume column")
    p.add_argument("--share-column", default="f_liquidBridgeShare", help="per-atom liquid-bridge share column")
    p.add_argument("--bridge-columns", metavar="xi=1,...,vb=10",
                   help="1-based columns of the bridge dump (keys xi yi zi xj yj zj idi idj vb; "
                        "defaults xi=1,yi=2,zi=3,xj=4,yj=5,zj=6,idi=7,idj=8,vb=10)")
    p.add_argument("--no-xdmf", action="store_true", help="do not write the XDMF file")
    p.add_argument("--compress", action="store_true", help="gzip the fields (~35 %% smaller, much slower to write)")
    prog = p.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None,
                      help="progress on stderr even when it is not a terminal")
    prog.add_argument("--no-progress", dest="progress", action="store_false")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def _mpi_comm():
    """COMM_WORLD when launched by mpirun with more than one rank, else None (no MPI init)."""
    size = int(os.environ.get("OMPI_COMM_WORLD_SIZE") or os.environ.get("PMI_SIZE") or
               os.environ.get("PMIX_SIZE") or 1)
    if size <= 1:
        return None
    try:
        from mpi4py import MPI
    except ImportError as exc:
        raise UserError(f"launched on {size} MPI ranks but mpi4py is not importable ({exc})") from None
    return MPI.COMM_WORLD


def _run_defaults(args):
    """RUN_DIR shortcut: dumps, output, dt and a z range from the run's layout and run.json."""
    from workflow import layout
    from workflow.cli.run_arg import resolve_run

    run = resolve_run(args.run, need=layout.run_json, what="DEM run description")
    atoms = args.atoms or layout.atoms_glob(run)
    bridges = args.bridges
    if bridges is None:
        import glob as _glob
        if _glob.glob(layout.bridges_glob(run)):
            bridges = layout.bridges_glob(run)
    out = args.out or str(layout.cg_file(run))
    rj = RunRecord.from_json(layout.run_json(run))
    dt = args.dt if args.dt is not None else rj.dt
    # the DEM runner records the bridge dump's columns; None: no liquid model, no bridge volumes
    names = rj.bridges_columns
    if names is None and "bridges_columns" not in rj.absent and args.bridges is None:
        bridges = None
    elif names is not None and args.bridge_columns is None:
        alias = {"id_i": "idi", "id_j": "idj", "bridge_volume": "vb"}
        keys = {alias.get(n, n): k + 1 for k, n in enumerate(names)}
        args.bridge_columns = ",".join(f"{k}={keys[k]}" for k in
                                       ("xi", "yi", "zi", "xj", "yj", "zj", "idi", "idj", "vb") if k in keys)
    heights = [float(h) for h in (rj.H_bed, rj.H) if h is not None]
    ztop = max(heights) + 3.0 * float(rj.d_p) if heights and rj.d_p is not None else None
    args.run_record = (run, rj)
    return atoms, bridges, out, dt, ztop


def _check_against_run(args, atoms: list[str], bridges: list[str] | None, cfg, setup):
    """RUN_DIR with its own dumps: the dump steps, and what every snapshot must hold
    (workflow/dem/dump_check.py); returns cfg with the expectation."""
    from dataclasses import replace

    from workflow import layout
    from workflow.dem.dump_check import check_run_dumps, expectation

    run, rj = args.run_record
    complete = CompletionRecord.from_json(layout.dem_complete(run)) if layout.dem_complete(run).exists() else None
    check_run_dumps(rj, complete, atoms, bridges, str(layout.dumps_dir(run)))
    mode = rj.liquid_mode
    if mode != "off":
        absent = [c for c in (cfg.film_column, cfg.share_column) if c not in setup.liquid_columns]
        if absent:
            raise UserError(f"{atoms[0]}: no column {', '.join(absent)} in the dumps of a run with liquid (mode "
                            f"{mode}); the fields would lack that liquid (check --film-column / --share-column)")
    return replace(cfg, expect=expectation(rj, complete, f"the run {run.name} (run.json, complete.json)"))


def _lock_run(arg: str, comm, rank: int) -> None:
    from workflow.cli.run_arg import resolve_run
    from workflow.locks import acquire

    err = None
    if rank == 0:
        try:
            acquire(resolve_run(arg, need=None), "cg")
        except UserError as exc:
            err = str(exc)
    if comm is not None:
        err = comm.bcast(err, root=0)
    if err:
        raise UserError(err)


def build_config(args, ztop=None, dt=None):
    from coarse_grain.bridges import BridgeColumns
    from coarse_grain.fields import CGConfig

    grid = pair(args.grid, "--grid", int)
    types = None
    if args.types:
        try:
            types = tuple(int(t) for t in args.types.split(","))
        except ValueError:
            raise UserError(f"--types: expected comma-separated integers, got '{args.types}'") from None
    with user_errors(ValueError):                   # CGConfig / BridgeColumns check their values
        return CGConfig(width=args.width, nx=grid[0], nz=grid[1], half=args.half,
                        xlim=pair(args.xlim, "--xlim"), zlim=pair(args.zlim, "--zlim"),
                        window=args.window, n_gl=args.n_gl, film_column=args.film_column,
                        share_column=args.share_column, bridge_columns=BridgeColumns.parse(args.bridge_columns),
                        dt=dt, types=types, wall=args.wall), ztop


def run(args) -> int:
    comm = _mpi_comm()
    rank = comm.Get_rank() if comm is not None else 0
    try:
        return _run(args, comm, rank)
    except UserError:
        if rank != 0:
            return 2  # every rank meets the same bad input; rank 0 reports it
        raise


def _run(args, comm, rank) -> int:
    from coarse_grain.dump_reader import DumpFormatError, expand_glob
    from coarse_grain.hdf5 import FieldWriter
    from coarse_grain.pipeline import coarse_grain, first_snapshot, preflight, window_time

    ztop = None
    dt = args.dt
    if args.run and (args.atoms or args.bridges):
        raise UserError(f"give RUN_DIR ({args.run}) or --atoms/--bridges, not both: the run names its own dumps")
    own_dumps = bool(args.run)       # RUN_DIR: the run's own dumps, checked against the run
    if args.run:
        atoms_glob, bridges_glob, out, dt, ztop = _run_defaults(args)
        _lock_run(args.run, comm, rank)  # one cg per run folder (workflow/locks.py)
    else:
        atoms_glob, bridges_glob, out = args.atoms, args.bridges, args.out
        if not atoms_glob or not out:
            raise UserError("give RUN_DIR, or --atoms GLOB and --out FILE.h5")
    if dt is not None and not (isinstance(dt, (int, float)) and dt > 0):
        raise UserError(f"--dt must be > 0, got {dt}")
    cfg, ztop = build_config(args, ztop, dt)
    if not str(out).endswith((".h5", ".hdf5")):
        raise UserError(f"--out: expected a .h5 file name, got '{out}'")
    output_file(out, "--out")
    from workflow.memory import CG_BYTES_PER_CELL, require
    require(float(cfg.nx) * float(cfg.nz) * CG_BYTES_PER_CELL, f"--grid {cfg.nx},{cfg.nz}")
    # validate before the long work: the dump files, the columns of the first snapshots, the grid
    # (coarse_grain reports bad input as FileNotFoundError / DumpFormatError / ValueError)
    with user_errors(FileNotFoundError, ValueError):
        inside = str(args.run_record[0]) if own_dumps else None   # RUN: its own regular files only
        atoms = expand_glob(atoms_glob, "atoms dump", inside=inside)
        bridges = expand_glob(bridges_glob, "bridges dump", inside=inside) if bridges_glob else None
        if ztop is not None and cfg.zlim is None:
            from dataclasses import replace
            first = first_snapshot(atoms)
            cfg = replace(cfg, zlim=(float(first.box[2, 0]), min(float(first.box[2, 1]), ztop)))
        setup = preflight(atoms, bridges, cfg)    # + the values of the first snapshots, a non-empty grid
        grid = setup.grid
        if own_dumps:
            cfg = _check_against_run(args, atoms, bridges, cfg, setup)
    writer = None
    if rank == 0:  # windows are written as they come: memory independent of the run length
        writer = FieldWriter(out, grid.nz, grid.nx, grid.cell_volume,
                             window_time=lambda steps: window_time(steps, cfg), compress=args.compress)
    try:
        with user_errors(DumpFormatError):        # a later snapshot's format (on any rank)
            attrs = coarse_grain(atoms, bridges, cfg, comm=comm, progress=args.progress,
                                 sink=writer if rank == 0 else (lambda *a: None))
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    if rank != 0:
        return 0
    nt = writer.nt
    if args.run and bridges:  # the run's wet-contact numbers N_c(z), for the C_liq(depth) variant
        from workflow.analysis import contacts
        from workflow.cli.run_arg import resolve_run
        contacts.store(writer, resolve_run(args.run, need=None), atoms, bridges, cfg.bridge_columns)
    writer.close(grid.x, grid.z, attrs, xdmf=not args.no_xdmf)
    from coarse_grain.hdf5 import liquid_summary

    liq = liquid_summary(out)
    rel = writer.max_rel_error
    total, in_grid = liq["liquid_snapshot_sum"], liq["liquid_in_grid_fraction"]
    summary = {"out": str(out), "windows": int(nt), "grid": [grid.nx, grid.nz],
               "kernel_width": attrs["kernel_width"], "snapshots": liq["snapshots"],
               "liquid_total": liq["liquid_total"], "liquid_in_domain": liq["liquid_in_domain"],
               "Q_integral_rel_error": rel, "liquid_columns": attrs["liquid_columns"],
               "liquid_in_grid_fraction": in_grid, "mpi_ranks": comm.Get_size() if comm is not None else 1}
    if not attrs["liquid_columns"] and not bridges:
        liquid = f"no liquid columns ({cfg.film_column}, {cfg.share_column} absent): Q = 0"
    elif not total:
        liquid = "the dumps hold no liquid: Q = 0"
    else:
        liquid = (f"|int Q - liquid| / liquid = {rel:.2e} (liquid from the dumps' "
                  f"{', '.join(attrs['liquid_columns'] + (['bridges'] if bridges else []))}; "
                  f"{100 * in_grid:.1f} % of it in the grid)")
    if args.json:
        print(dumps(summary))
    else:
        per = (f"{cfg.window} snapshots" if len(atoms) % cfg.window == 0 and len(atoms) >= cfg.window else
               f"up to {min(cfg.window, len(atoms))} of the {len(atoms)} snapshots")   # the last window may be shorter
        print(f"wetshear cg: wrote {out}: {nt} windows of {per}, "
              f"{grid.nx} x {grid.nz} cells, w = {summary['kernel_width']:.4g}, {liquid}")
    sys.stdout.flush()
    return 0
