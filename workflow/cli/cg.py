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
    p.add_argument("--film-column", default=None, metavar="NAME",
                   help="per-atom film volume column (default f_liquidFilmVolume; none: the dumps have no films)")
    p.add_argument("--share-column", default=None, metavar="NAME",
                   help="per-atom liquid-bridge share column (default f_liquidBridgeShare; none: no bridges)")
    p.add_argument("--open-system", action="store_true",
                   help="the atom count or the total liquid may change between snapshots (insertion, outflow, a "
                        "liquid model that does not conserve); by default every snapshot of --atoms must hold "
                        "the first one's atom count and total liquid")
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


def _check_against_run(args, atoms: list[str], bridges: list[str] | None, cfg, setup, first):
    """RUN_DIR with its own dumps: the dump steps, and what every snapshot must hold
    (workflow/dem/dump_check.py); returns cfg with the expectation."""
    from dataclasses import replace

    from workflow import layout
    from workflow.dem.dump_check import check_run_dumps, expectation, wall_bridges

    run, rj = args.run_record
    complete = CompletionRecord.from_json(layout.dem_complete(run)) if layout.dem_complete(run).exists() else None
    check_run_dumps(rj, complete, atoms, bridges, str(layout.dumps_dir(run)))
    mode = rj.liquid_mode
    if mode != "off":
        absent = [c or n for c, n in ((cfg.film_column, "--film-column none"), (cfg.share_column, "--share-column none"))
                  if c not in setup.liquid_columns]
        if absent:
            raise UserError(f"{atoms[0]}: no column {', '.join(absent)} in the dumps of a run with liquid (mode "
                            f"{mode}); the fields would lack that liquid (check --film-column / --share-column)")
    return replace(cfg, expect=expectation(rj, complete, f"the run {run.name} (run.json, complete.json)",
                                           first_atoms=first.n, walls=wall_bridges(layout.input_copy(run))))


#: the liquid columns of a wetshear dump (docs/coarse_graining.md, "Inputs")
LIQUID_DEFAULTS = {"film": "f_liquidFilmVolume", "share": "f_liquidBridgeShare"}


def _liquid_column(value: str | None, kind: str) -> str:
    """The column of --film-column / --share-column: the default name, or '' for `none` (not read)."""
    if value is None:
        return LIQUID_DEFAULTS[kind]
    if value.strip().lower() == "none":
        return ""
    if not value.strip() or any(c.isspace() for c in value):
        raise UserError(f"--{kind}-column {value!r}: give a column name of the dump's ITEM: ATOMS line, or none")
    return value


def _check_liquid_columns(args, first, cfg) -> None:
    """The liquid columns the options name are the dumps' (--atoms): a named column that the first
    snapshot lacks, or a wetshear dump with one of its two liquid columns only, would be read as
    zero liquid (a misspelt --film-column drops the film liquid)."""
    for kind, given, col in (("film", args.film_column, cfg.film_column), ("share", args.share_column, cfg.share_column)):
        if given is not None and col and not first.has(col):
            near = [c for c in first.columns if c.lower().startswith("f_") or "liquid" in c.lower()]
            raise UserError(f"{first.where()}: no column {col} (--{kind}-column): the {kind} liquid would be read as "
                            f"zero (columns that could be meant: {', '.join(near) or 'none'}; all: "
                            f"{' '.join(first.columns)})")
    present = {k: first.has(v) for k, v in LIQUID_DEFAULTS.items()}
    defaults = {"film": args.film_column is None, "share": args.share_column is None}
    if present["film"] != present["share"] and all(defaults.values()):
        have, lack = ("film", "share") if present["film"] else ("share", "film")
        raise UserError(f"{first.where()}: has the liquid column {LIQUID_DEFAULTS[have]} but no "
                        f"{LIQUID_DEFAULTS[lack]}: the {lack} liquid would be read as zero; name its column with "
                        f"--{lack}-column NAME, or give --{lack}-column none if the dumps have no {lack} liquid")


def _run_of_dumps(atoms: list[str]):
    """The wetshear run whose dump folder (RUN/dem/dumps, workflow/layout.py) holds every file of
    --atoms, when RUN/dem/run.json is beside it; else None."""
    from pathlib import Path

    from workflow import layout

    folders = {Path(a).resolve().parent for a in atoms}
    if len(folders) != 1:
        return None
    d = folders.pop()
    run = d.parent.parent
    if d != layout.dumps_dir(run) or not layout.run_json(run).is_file():
        return None
    return run


def _dumps_expectation(atoms: list[str], first, args):
    """--atoms without RUN_DIR: what every snapshot must hold, unless --open-system.  The atom count
    of the first snapshot (a closed cell neither gains nor loses atoms: lost atoms are an error);
    and for the dumps of a wetshear run (its dem/dumps folder, with run.json beside it) the run's
    atom count and total liquid, as `wetshear cg RUN` checks them (docs/coarse_graining.md,
    "Checks").  Dumps of unknown origin may change their liquid (another liquid model): their
    total liquid is reported, not checked."""
    from coarse_grain.fields import RunExpectation
    from workflow import layout
    from workflow.dem.dump_check import LIQUID_RTOL, expectation, wall_bridges

    if args.open_system:
        return None
    hint = "; give --open-system if the dumps' atoms or liquid may change"
    run = _run_of_dumps(atoms)
    if run is not None:
        from dataclasses import replace

        rj = RunRecord.from_json(layout.run_json(run))
        complete = CompletionRecord.from_json(layout.dem_complete(run)) if layout.dem_complete(run).exists() else None
        exp = expectation(rj, complete, f"the run {run.name} ({layout.run_json(run)})", first_atoms=first.n,
                          walls=wall_bridges(layout.input_copy(run)))
        return replace(exp, complete=False, hint=hint)     # a glob may take the first files of a run only
    return RunExpectation(n_atoms=first.n, liquid_rtol=LIQUID_RTOL,
                          source=f"the first snapshot ({first.path}, timestep {first.step})", hint=hint)


#: bytes per cell and window of fields.h5: the field datasets of coarse_grain.pipeline.finish_window
FIELDS_PER_WINDOW = 10


def _free_bytes(path) -> float | None:
    """Free bytes of the file system that will hold ``path`` (its nearest existing folder)."""
    import shutil
    from pathlib import Path

    d = Path(path).absolute().parent
    while not d.exists() and d != d.parent:
        d = d.parent
    try:
        return float(shutil.disk_usage(d).free)
    except OSError:
        return None


def _check_disk(out, n_files: int, cfg, compress: bool) -> None:
    """Refuse before the long work when fields.h5 cannot fit: at least one snapshot per dump file,
    so ceil(files / window) windows of FIELDS_PER_WINDOW fields of nz x nx doubles."""
    if compress:
        return                      # gzip's ratio is not known in advance (the write errors still stop it)
    windows = -(-n_files // cfg.window)
    need = float(windows) * FIELDS_PER_WINDOW * cfg.nx * cfg.nz * 8.0
    free = _free_bytes(out)
    if free is not None and need > free:
        raise UserError(f"{out}: the fields need at least {need / 1e6:.3g} MB ({windows} windows of "
                        f"{FIELDS_PER_WINDOW} fields on {cfg.nx} x {cfg.nz} cells), the file system has "
                        f"{free / 1e6:.3g} MB free")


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
    film, share = _liquid_column(args.film_column, "film"), _liquid_column(args.share_column, "share")
    with user_errors(ValueError):                   # CGConfig / BridgeColumns check their values
        return CGConfig(width=args.width, nx=grid[0], nz=grid[1], half=args.half,
                        xlim=pair(args.xlim, "--xlim"), zlim=pair(args.zlim, "--zlim"),
                        window=args.window, n_gl=args.n_gl, film_column=film,
                        share_column=share, bridge_columns=BridgeColumns.parse(args.bridge_columns),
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
    from coarse_grain.hdf5 import FieldWriter, WriteError
    from coarse_grain.pipeline import coarse_grain, first_snapshot, preflight, window_time

    ztop = None
    dt = args.dt
    if args.run and (args.atoms or args.bridges):
        raise UserError(f"give RUN_DIR ({args.run}) or --atoms/--bridges, not both: the run names its own dumps")
    own_dumps = bool(args.run)       # RUN_DIR: the run's own dumps, checked against the run
    if args.open_system and own_dumps:
        raise UserError(f"--open-system: the dumps of RUN_DIR ({args.run}) are checked against the run that wrote "
                        "them; --open-system is for --atoms dumps")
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
        first = first_snapshot(atoms)
        if ztop is not None and cfg.zlim is None:
            from dataclasses import replace
            cfg = replace(cfg, zlim=(float(first.box[2, 0]), min(float(first.box[2, 1]), ztop)))
        setup = preflight(atoms, bridges, cfg)    # + the values of the first snapshots, a non-empty grid
        grid = setup.grid
        if own_dumps:
            cfg = _check_against_run(args, atoms, bridges, cfg, setup, first)
        else:
            from dataclasses import replace
            _check_liquid_columns(args, first, cfg)
            cfg = replace(cfg, expect=_dumps_expectation(atoms, first, args))
    if rank == 0:
        _check_disk(out, len(atoms), cfg, args.compress)
    writer = None
    # every write error of the fields (a full disk, a quota, a file size limit) is one line, and the
    # temporary file is removed: nothing half-written (coarse_grain.hdf5.FieldWriter)
    with user_errors(WriteError):
        if rank == 0:  # windows are written as they come: memory independent of the run length
            writer = FieldWriter(out, grid.nz, grid.nx, grid.cell_volume,
                                 window_time=lambda steps: window_time(steps, cfg), compress=args.compress)
        try:
            with user_errors(DumpFormatError):        # a later snapshot's format (on any rank)
                attrs = coarse_grain(atoms, bridges, cfg, comm=comm, progress=args.progress,
                                     sink=writer if rank == 0 else (lambda *a: None))
            if rank != 0:
                return 0
            nt = writer.nt
            if args.run and bridges:  # the run's wet-contact numbers N_c(z), for the C_liq(depth) variant
                from workflow.analysis import contacts
                from workflow.cli.run_arg import resolve_run
                contacts.store(writer, resolve_run(args.run, need=None), atoms, bridges, cfg.bridge_columns)
            writer.close(grid.x, grid.z, attrs, xdmf=not args.no_xdmf)
        except BaseException:
            if writer is not None:
                writer.abort()
            raise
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
        change = liq.get("liquid_change")
        if cfg.expect is not None and cfg.expect.liquid_total is None and change is not None and change > 1e-9:
            liquid += (f"; the total liquid changes by up to {100 * change:.3g} % between windows (not checked: "
                       "dumps of no known run)")
        wall = liq.get("wall_bridge_fraction")
        if bridges and wall is not None and abs(wall) > 1e-9:   # 0 to round-off in wetshear's scenes
            liquid += (f"; wall-bridge liquid {100 * wall:.3g} % (shares beyond half their pair bridges, put at "
                       "the particle centres)")
    if args.json:
        print(dumps(summary))
    else:
        per = (f"{cfg.window} snapshots" if len(atoms) % cfg.window == 0 and len(atoms) >= cfg.window else
               f"up to {min(cfg.window, len(atoms))} of the {len(atoms)} snapshots")   # the last window may be shorter
        print(f"wetshear cg: wrote {out}: {nt} windows of {per}, "
              f"{grid.nx} x {grid.nz} cells, w = {summary['kernel_width']:.4g}, {liquid}")
    sys.stdout.flush()
    return 0
