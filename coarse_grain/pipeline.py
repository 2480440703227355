# SPDX-License-Identifier: GPL-2.0-or-later
"""Dumps -> time-windowed fields: stream the snapshots, pair atoms and bridges by timestep,
average over windows of N snapshots, optionally spread the windows over MPI ranks.

Window k holds snapshots [k N, (k+1) N) (the last one may be shorter: see the
``n_snapshots`` scalar).  Under MPI window k is computed by rank k % size with the very
same code as in serial (with one BLAS thread: coarse_grain.blas); windows go in rounds of
``size`` (one per rank), gathered on rank 0 at the end of each round and handed to a sink
in order, so results are bitwise identical for any number of ranks and memory does not
grow with the run.  Every rank streams all files but parses only the rows of its
snapshots.  Every snapshot is checked as it is parsed (coarse_grain.checks), and every
window's integral of Q against the dumps' liquid in the grid.
"""
from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from coarse_grain.blas import single_thread
from coarse_grain.bridges import read_bridges
from coarse_grain.checks import conservation_error
from coarse_grain.dump_reader import DumpFormatError, Snapshot, TruncatedSnapshotWarning, iter_snapshots
from coarse_grain.fields import COUNT_FIELD, SCALARS, SUM_FIELDS, CGConfig, Setup, make_setup, snapshot_sums
from coarse_grain.progress import Progress
from coarse_grain.result import FIELD_UNITS, CGFields

VY_RHO_FLOOR = 1e-6  # v_y is NaN where rho < this fraction of the window's max rho


def first_snapshot(paths: Sequence[str]) -> Snapshot:
    """The first complete snapshot of the files (an empty file is an error)."""
    for snap in iter_snapshots(paths):
        return snap
    raise DumpFormatError(f"no complete snapshot in {paths[0]}" + (" ..." if len(paths) > 1 else ""))


def preflight(atoms_paths: Sequence[str], bridges_paths: Sequence[str] | None, cfg: CGConfig) -> Setup:
    """What can be checked before the long work: the first atoms snapshot (columns, values,
    a grid that holds particles) and the first bridges snapshot (column map, values)."""
    setup = make_setup(first_snapshot(atoms_paths), cfg)
    if bridges_paths:
        read_bridges(first_snapshot(bridges_paths), cfg.bridge_columns, pos_tol=setup.pos_tol)
    return setup


def finish_window(sums: dict[str, np.ndarray], nsnap: int, dx: float, periodic_x: bool) -> dict[str, np.ndarray]:
    """Window means -> Q, v_y = <p_y>/<rho>, shear rate dv_y/dx (central differences)."""
    out = {k: v / nsnap for k, v in sums.items() if k != COUNT_FIELD}
    out[COUNT_FIELD] = sums[COUNT_FIELD]
    out["Q"] = out["Q_film"] + out["Q_bridge"]
    rho = out["rho"]
    dense = rho > VY_RHO_FLOOR * max(float(rho.max()), 0.0)
    vy = np.full_like(rho, np.nan)
    np.divide(out["py"], rho, out=vy, where=dense & (rho > 0))
    out["vy"] = vy
    # saturation: liquid per solid volume, Q / solid fraction (docs/model.md §4), so that a band that
    # compacts or dilates is not read as liquid migrating; NaN where there are no particles
    phi = out["solid_fraction"]
    sat = np.full_like(phi, np.nan)
    np.divide(out["Q"], phi, out=sat, where=phi > VY_RHO_FLOOR * max(float(phi.max()), 0.0))
    out["saturation"] = sat
    if periodic_x:
        out["shear_rate"] = (np.roll(vy, -1, axis=-1) - np.roll(vy, 1, axis=-1)) / (2 * dx)
    else:
        out["shear_rate"] = np.gradient(vy, dx, axis=-1)
    return out


def _paired(atoms_paths, bridges_paths):
    """(atoms, bridges or None) snapshot pairs with equal timesteps, plus the atoms path."""
    bridges_iter = iter_snapshots(bridges_paths) if bridges_paths else None
    pending = None
    for snap in iter_snapshots(atoms_paths):
        partner = None
        if bridges_iter is not None:
            while pending is None or pending.step < snap.step:
                pending = next(bridges_iter, None)
                if pending is None:
                    raise DumpFormatError(f"{snap.where()}: no bridges snapshot at timestep {snap.step} "
                                          f"(bridge dumps end earlier)")
            if pending.step != snap.step:
                raise DumpFormatError(f"{snap.where()}: no bridges snapshot at timestep {snap.step} "
                                      f"(next one is timestep {pending.step} in {pending.path})")
            partner = pending
        yield snap, partner


class _Collect:
    """Default sink: keeps the windows in memory (for the in-memory CGFields result)."""

    def __init__(self):
        self.windows = {}

    def __call__(self, k, fields, scalars, steps):
        self.windows[k] = (fields, scalars, steps)


def coarse_grain(atoms_paths: Sequence[str], bridges_paths: Sequence[str] | None, cfg: CGConfig,
                 comm=None, progress: bool | None = None, sink=None):
    """Coarse-grain the dumps.

    Without ``sink``: returns the fields as a CGFields on rank 0 (None on other ranks).
    With ``sink(k, fields, scalars, steps)``: each finished window is handed to it on rank 0,
    in order, as soon as its round of ``size`` windows is done (memory independent of the
    run length); returns the attributes dict (see :func:`run_attrs`) on rank 0.
    """
    rank, size = (comm.Get_rank(), comm.Get_size()) if comm is not None else (0, 1)
    if rank != 0:
        warnings.simplefilter("ignore")  # rank 0 reports reader warnings once
    setup = preflight(atoms_paths, bridges_paths, cfg)
    grid = setup.grid
    collect = sink is None
    sink = _Collect() if collect else sink
    state = {"acc": None, "done": {}, "error": None, "round": 0, "delivered": 0, "sink_error": None}
    bar = Progress(len(atoms_paths), "cg", enabled=progress if rank == 0 else False)
    files_done = set()

    def flush():
        """End of a round: close this rank's window, share errors, deliver on rank 0 in order."""
        if state["acc"] is not None:
            if state["error"] is None:
                k = state["acc"][0]
                try:
                    state["done"][k] = _close(state["acc"], grid)
                except DumpFormatError as exc:
                    if comm is None:
                        raise
                    state["error"] = exc.args[0]
            state["acc"] = None
        mine, state["done"] = state["done"], {}
        if comm is not None:
            errors = [e for e in comm.allgather(state["error"]) if e]
            if errors:
                raise DumpFormatError(errors[0])
            parts = comm.gather(mine, root=0)
            if rank == 0:
                mine = {k: v for part in parts for k, v in part.items()}
        if rank == 0:
            for k in sorted(mine):
                if state["sink_error"] is not None:
                    break
                try:
                    sink(k, *mine[k])
                except Exception as exc:  # noqa: BLE001  (e.g. a full disk: the other ranks must not
                    if comm is None:      # wait for rank 0 in the next round; it is raised at the end)
                        raise
                    state["sink_error"] = exc
                    break
                state["delivered"] += 1

    strict = cfg.expect is not None and cfg.expect.complete
    try:
        with warnings.catch_warnings():
            if strict:               # the dumps of a finished run: a cut-short one is damage
                warnings.simplefilter("error", TruncatedSnapshotWarning)
            _loop(atoms_paths, bridges_paths, cfg, setup, grid, comm, rank, size, state, bar, files_done, flush)
        flush()
        bar.update(len(atoms_paths))
    except TruncatedSnapshotWarning as exc:
        raise DumpFormatError(f"{exc.args[0]}; {cfg.expect.source} is finished, so its dumps must be whole") from None
    finally:
        bar.close()
    if rank != 0:
        return None
    if state["sink_error"] is not None:
        raise state["sink_error"]
    if state["delivered"] == 0:
        raise DumpFormatError(f"no complete snapshot in {atoms_paths[0]}")
    attrs = run_attrs(setup, cfg, atoms_paths, bridges_paths, size)
    if not collect:
        return attrs
    return _assemble(sink.windows, setup, cfg, attrs)


def _loop(atoms_paths, bridges_paths, cfg, setup, grid, comm, rank, size, state, bar, files_done, flush):
    """The snapshots of every window of this rank, summed into state["acc"] (coarse_grain)."""
    for index, (snap, partner) in enumerate(_paired(atoms_paths, bridges_paths)):
        files_done.add(snap.path)
        bar.update(len(files_done) - 1, f"timestep {snap.step}")
        k = index // cfg.window
        if k // size != state["round"]:
            flush()
            state["round"] = k // size
        if k % size != rank or state["error"] is not None:
            continue
        try:
            with single_thread():  # bitwise identical for any number of ranks/threads
                fields, scal = snapshot_sums(snap, partner, setup, cfg)
        except Exception as exc:  # noqa: BLE001  (every MPI rank must learn of it, or they hang)
            if comm is None:
                raise
            known = isinstance(exc, (DumpFormatError, ValueError, OSError))
            state["error"] = (f"{exc.args[0] if exc.args else exc}" if known
                              else f"rank {rank}: {type(exc).__name__}: {exc}")
            continue
        acc = state["acc"]
        if acc is None:
            acc = state["acc"] = [k, {name: np.zeros((grid.nz, grid.nx)) for name in SUM_FIELDS + (COUNT_FIELD,)},
                                  dict.fromkeys(SCALARS, 0.0), [], snap.path]
        for name, arr in fields.items():
            acc[1][name] += arr
        for name, val in scal.items():
            acc[2][name] += val
        acc[3].append(snap.step)


def window_time(steps, cfg: CGConfig) -> tuple[float, float]:
    """(t, step) of a window: the centre of its first and last timestep; t = step dt (or step)."""
    step = 0.5 * (steps[0] + steps[-1])
    return (step * cfg.dt if cfg.dt else step), step


def _close(acc, grid):
    """Window means; its integral of Q checked against the dumps' liquid in the grid."""
    k, sums, scal, steps, path = acc
    n = len(steps)
    fields = finish_window(sums, n, grid.dx, grid.periodic_x)
    scal = {name: val / n for name, val in scal.items()}
    scal["n_snapshots"] = float(n)
    scal["Q_integral"] = float(np.sum(fields["Q"])) * grid.cell_volume
    conservation_error(scal["Q_integral"], scal["liquid_in_domain"],
                       f"{path}: window {k} (timesteps {steps[0]}-{steps[-1]})", total=scal["liquid_total"])
    return fields, scal, steps


def _assemble(windows: dict, setup: Setup, cfg: CGConfig, attrs: dict) -> CGFields:
    order = sorted(windows)
    names = list(windows[order[0]][0])
    fields = {name: np.stack([windows[k][0][name] for k in order]) for name in names}
    scalars = {name: np.array([windows[k][1][name] for k in order]) for name in windows[order[0]][1]}
    times = np.array([window_time(windows[k][2], cfg) for k in order])
    grid = setup.grid
    return CGFields(x=grid.x, z=grid.z, t=times[:, 0], step=times[:, 1], fields=fields, scalars=scalars,
                    attrs=attrs)


def run_attrs(setup: Setup, cfg: CGConfig, atoms_paths, bridges_paths, nranks) -> dict:
    """The attributes of a CG file (kernel, grid, units, window, sources)."""
    grid = setup.grid
    return {
        "kernel": "gaussian", "kernel_width": setup.width, "kernel_cut": cfg.cut,
        "window": cfg.window, "n_gl": cfg.n_gl, "half": cfg.half,
        "nx": grid.nx, "nz": grid.nz, "dx": grid.dx, "dz": grid.dz,
        "x_lo": grid.x_lo, "x_hi": grid.x_hi, "z_lo": grid.z_lo, "z_hi": grid.z_hi,
        "x_mid": setup.x_mid, "length_y": grid.length_y,
        "periodic_x": grid.periodic_x, "periodic_z": grid.periodic_z,
        "length_unit": "m (the dump's length unit)", "units": "SI (the dump's units)",
        "t_unit": "s" if cfg.dt else "timestep", "dt": cfg.dt or 0.0,
        "wall_treatment": cfg.wall,
        "film_column": cfg.film_column, "share_column": cfg.share_column,
        "bridge_columns": ",".join(f"{k}={getattr(cfg.bridge_columns, k)}" for k in
                                   ("xi", "yi", "zi", "xj", "yj", "zj", "idi", "idj", "vb")),
        "liquid_columns": list(setup.liquid_columns),
        "atoms_sources": list(atoms_paths), "bridges_sources": list(bridges_paths or []),
        "field_units": {k: v for k, v in FIELD_UNITS.items()}, "mpi_ranks": nranks,
    }
