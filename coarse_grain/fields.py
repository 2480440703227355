# SPDX-License-Identifier: GPL-2.0-or-later
"""Continuum fields of one snapshot: liquid Q (film + bridge), solid fraction, density,
momentum, particle counts (docs/model.md §4).  Lengths and fields in the dump's units
(SI for wetshear): Q and solid fraction are volume per volume, rho in kg/m^3, p_y in
kg/(m^2 s), v_y = p_y / rho in m/s, shear rate dv_y/dx in 1/s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from coarse_grain.bridges import BridgeColumns, Bridges, gauss_legendre_points, read_bridges
from coarse_grain.checks import check_atom_values, check_positions, coordinate_column, position_tolerance
from coarse_grain.dump_reader import DumpFormatError, Snapshot
from coarse_grain.grid import Grid
from coarse_grain.kernel import DEFAULT_CUT, cell_counts, deposit

SUM_FIELDS = ("Q_film", "Q_bridge", "solid_fraction", "rho", "py")
COUNT_FIELD = "count"
SCALARS = ("liquid_total", "liquid_in_domain", "film_total", "share_total", "bridge_total",
           "wall_bridge_total", "mass_total", "n_atoms", "n_bridges")


#: the most Gauss-Legendre points per bridge line integral (docs/coarse_graining.md)
MAX_GL_POINTS = 64
#: the largest window and atom type: LIGGGHTS' int, and what an HDF5 attribute stores
MAX_INT = 2 ** 31 - 1


@dataclass(frozen=True)
class RunExpectation:
    """What every snapshot of one run must hold (the dumps checked against the run that wrote
    them): ``n_atoms`` atoms, and a total liquid (films + bridge shares + bridges) of
    ``liquid_total`` to ``liquid_rtol``, since a run conserves its liquid to 1e-12 and a jump
    means the snapshot is not of this run or is damaged.  ``source`` names the run's record in
    messages.  Either value may be None (not checked).  ``complete``: the run has finished, so
    none of its dumps may be cut short."""

    n_atoms: int | None = None
    liquid_total: float | None = None
    liquid_rtol: float = 1e-9
    source: str = "the run"
    complete: bool = False      # a finished run: a truncated last snapshot is an error, not skipped
    #: False: the run has no wall bridges (wetshear's walls are glued particles, its safety walls
    #: have no cohesion), so every atom's share is exactly half its pair bridges and any other
    #: wall-bridge part means the bridge volumes disagree with the shares; None: not known
    wall_bridges: bool | None = None
    hint: str = ""              # appended to the atom-count and total-liquid errors (e.g. an option)


@dataclass(frozen=True)
class CGConfig:
    """Coarse-graining settings.

    width: kernel standard deviation w (dump length unit); None -> one mean particle
    diameter of the first snapshot.  nx, nz: cells.  half: grid over x >= centre of the cell
    only, particles of the other half folded onto it by the symmetry x -> -x, v_y -> -v_y.
    xlim / zlim: domain (default: the box of the first snapshot).  window: snapshots per
    time window.  n_gl: Gauss-Legendre points per bridge.  film/share: per-atom columns of
    the film volume and of the liquid-bridge share (absent columns count as zero liquid).
    """

    width: float | None = None
    nx: int = 400
    nz: int = 100
    half: bool = False
    xlim: tuple[float, float] | None = None
    zlim: tuple[float, float] | None = None
    window: int = 5
    n_gl: int = 3
    cut: float = DEFAULT_CUT
    film_column: str = "f_liquidFilmVolume"
    share_column: str = "f_liquidBridgeShare"
    bridge_columns: BridgeColumns = field(default_factory=BridgeColumns)
    dt: float | None = None  # time per timestep (s); None -> t in timesteps
    types: tuple[int, ...] | None = None  # atom types to include (None: all)
    wall: str = "mirror"  # kernel at non-periodic domain edges: "mirror" or "renormalise"
    expect: RunExpectation | None = None  # the run the dumps must be of (None: not checked)

    def __post_init__(self):
        if self.width is not None and not self.width > 0:
            raise ValueError(f"--width must be > 0, got {self.width}")
        if self.window < 1:
            raise ValueError(f"--window must be >= 1, got {self.window}")
        if self.window > MAX_INT:
            raise ValueError(f"--window must be <= {MAX_INT} (snapshots per window), got {self.window}")
        if self.types is not None and not all(0 < t <= MAX_INT for t in self.types):
            raise ValueError(f"--types must be atom types in 1 .. {MAX_INT}, got {','.join(map(str, self.types))}")
        if not 1 <= self.n_gl <= MAX_GL_POINTS:
            raise ValueError(f"--n-gl {self.n_gl}: Gauss-Legendre points per bridge must lie in 1 .. {MAX_GL_POINTS} "
                             "(a bridge is shorter than the kernel width: 3 are exact to its 5th moment; numpy's "
                             "nodes for n points take an n x n matrix)")
        if self.wall not in ("mirror", "renormalise"):
            raise ValueError(f"--wall must be mirror or renormalise, got {self.wall!r}")
        if self.nx < 2 or self.nz < 2:
            raise ValueError(f"--grid must be at least 2,2, got {self.nx},{self.nz}")
        if self.width is not None and not math.isfinite(self.width):
            raise ValueError(f"--width must be finite, got {self.width}")
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"--dt must be finite and > 0, got {self.dt}")
        for opt, lim in (("--xlim", self.xlim), ("--zlim", self.zlim)):
            if lim is not None and not all(math.isfinite(v) for v in lim):
                raise ValueError(f"{opt} must be two finite numbers, got {lim[0]},{lim[1]}")


@dataclass(frozen=True)
class Setup:
    """What the first snapshot fixes for the whole run: grid, kernel width, x symmetry centre,
    how far outside the box a centre may lie (pos_tol, m: coarse_grain.checks) and which
    liquid columns the dumps have (every snapshot must have the same ones)."""

    grid: Grid
    width: float
    x_mid: float
    pos_tol: float = 0.0
    liquid_columns: tuple[str, ...] = ()


def _coords(snap: Snapshot, axis: int) -> np.ndarray:
    """Positions along ``axis`` from x/y/z, xu/yu/zu or xs/ys/zs (scaled), wrapped into the
    box along a periodic axis (those outside it only: the others are left bit for bit)."""
    name = coordinate_column(snap, axis)
    lo, hi = snap.box[axis]
    if name is None:
        return snap.column("xyz"[axis])  # raises: missing column
    c = snap.column(name)
    if name.endswith("s"):
        c = lo + c * (hi - lo)
    if snap.periodic[axis]:
        out = (c < lo) | (c >= hi)
        if out.any():
            c = np.where(out, lo + np.mod(c - lo, hi - lo), c)
    return c


def _radius(snap: Snapshot) -> np.ndarray:
    if snap.has("radius") or not snap.has("diameter"):
        return snap.column("radius")
    return 0.5 * snap.column("diameter")


def _mass(snap: Snapshot, radius: np.ndarray) -> np.ndarray:
    if snap.has("mass") or not snap.has("density"):
        return snap.column("mass")
    return snap.column("density") * (4.0 / 3.0) * np.pi * radius ** 3


def select_types(snap: Snapshot, types) -> Snapshot:
    """The snapshot restricted to atoms of the given types."""
    keep = np.isin(snap.column("type").astype(np.int64), np.asarray(types, dtype=np.int64))
    return Snapshot(snap.path, snap.step, snap.box, snap.periodic, snap.columns, snap.data[keep],
                    snap.kind, snap.line)


def check_atoms(snap: Snapshot) -> None:
    """Fail early (naming file, timestep and column) if a needed per-atom column is missing."""
    if snap.kind != "atoms":
        raise DumpFormatError(f"{snap.where()}: a `dump local` (ITEM: ENTRIES), not a per-atom dump")
    for axis in (0, 2):
        _coords(snap, axis)
    _radius(snap)
    _mass(snap, np.ones(snap.n))
    snap.column("vy")


def _value_rules(snap: Snapshot, cfg: CGConfig, liquid_columns) -> dict[str, str]:
    """The per-atom columns the fields use -> "finite" / "nonneg" (coarse_grain.checks)."""
    rules = {v: "finite" for v in ("vx", "vy", "vz") if v == "vy" or snap.has(v)}
    rules["radius" if snap.has("radius") or not snap.has("diameter") else "diameter"] = "positive"
    rules["mass" if snap.has("mass") or not snap.has("density") else "density"] = "positive"
    for name in (cfg.film_column, cfg.share_column):
        if snap.has(name) != (name in liquid_columns):
            state = "has" if snap.has(name) else "lacks"
            raise DumpFormatError(f"{snap.where()}: {state} the liquid column '{name}' but the first "
                                  "snapshot does not (every snapshot needs the same liquid columns)")
        if name in liquid_columns:
            rules[name] = "nonneg"
    return rules


def check_snapshot(snap: Snapshot, setup: Setup, cfg: CGConfig, with_bridges: bool) -> None:
    """Every per-atom value the fields use, checked (coarse_grain.checks): an error names the
    file, timestep, line and column of the first bad one."""
    check_atoms(snap)
    ints = (("id",) if with_bridges and snap.has("id") else ()) + (("type",) if cfg.types is not None else ())
    check_atom_values(snap, _value_rules(snap, cfg, setup.liquid_columns), ints)
    check_positions(snap, setup.pos_tol)
    if snap.has("id"):
        ids = snap.column("id")
        uniq, counts = np.unique(ids, return_counts=True)
        if uniq.size != ids.size:
            raise DumpFormatError(f"{snap.where()}: atom id(s) {', '.join(str(int(i)) for i in uniq[counts > 1][:5])} "
                                  "appear more than once (a damaged or concatenated dump)")
    exp = cfg.expect
    if exp is not None and exp.n_atoms is not None and snap.n != exp.n_atoms:
        raise DumpFormatError(f"{snap.where()}: holds {snap.n} atoms, {exp.source} has {exp.n_atoms} "
                              f"(atoms missing from the snapshot, or a snapshot of another run){exp.hint}")


def check_liquid_total(snap: Snapshot, total: float, cfg: CGConfig) -> None:
    """The snapshot's total liquid against the run's (RunExpectation), when it is known."""
    exp = cfg.expect
    if exp is None or exp.liquid_total is None or cfg.types is not None:
        return
    rel = abs(total - exp.liquid_total) / abs(exp.liquid_total) if exp.liquid_total else abs(total)
    if not rel <= exp.liquid_rtol:
        raise DumpFormatError(f"{snap.where()}: total liquid {total:.12g} m^3, {exp.source} holds {exp.liquid_total:.12g} "
                              f"(relative difference {rel:.2g}, more than {exp.liquid_rtol:g}; a run conserves its "
                              f"liquid): the snapshot is of another run, damaged, or its film/share columns are missing"
                              f"{exp.hint}")


def make_setup(snap: Snapshot, cfg: CGConfig) -> Setup:
    """Grid and kernel width from the first atoms snapshot (checked: coarse_grain.checks)
    and the configuration; an error if no particle of that snapshot lies in the grid."""
    check_atoms(snap)
    liquid = tuple(c for c in (cfg.film_column, cfg.share_column) if snap.has(c))
    ints = ("type",) if cfg.types is not None else ()
    check_atom_values(snap, _value_rules(snap, cfg, liquid), ints)
    radius = _radius(snap)
    pos_tol = position_tolerance(radius)
    check_positions(snap, pos_tol)
    width = cfg.width
    if width is None:
        if radius.size == 0:
            raise DumpFormatError(f"{snap.where()}: no atoms to take the default kernel width "
                                  "(one diameter) from: give --width")
        width = float(2.0 * radius.mean())
    xlo, xhi = cfg.xlim if cfg.xlim else tuple(snap.box[0])
    zlo, zhi = cfg.zlim if cfg.zlim else tuple(snap.box[2])
    x_mid = 0.5 * (xlo + xhi)
    periodic_x = bool(snap.periodic[0]) and cfg.xlim is None and not cfg.half
    periodic_z = bool(snap.periodic[2]) and cfg.zlim is None
    if cfg.half:
        xlo = x_mid
    ly = float(snap.box[1, 1] - snap.box[1, 0])
    grid = Grid(float(xlo), float(xhi), float(zlo), float(zhi), cfg.nx, cfg.nz, ly, periodic_x, periodic_z)
    if cfg.wall == "mirror" or periodic_z:
        if cfg.cut * width > grid.z_hi - grid.z_lo - grid.dz:
            raise ValueError(f"kernel reach {cfg.cut:g} x width {width:g} exceeds the z extent "
                             f"{grid.z_hi - grid.z_lo:g} of the grid: use a smaller --width or a taller --zlim")
    setup = Setup(grid=grid, width=width, x_mid=x_mid, pos_tol=pos_tol, liquid_columns=liquid)
    _in_grid(snap if cfg.types is None else select_types(snap, cfg.types), setup, cfg)
    return setup


def _in_grid(atoms: Snapshot, setup: Setup, cfg: CGConfig):
    """(x, z, sign, ok): centres (folded onto x >= x_mid with --half, sign = -1 for the folded
    ones) and the mask of those in the grid; an error if there are none."""
    grid = setup.grid
    if atoms.n == 0:
        raise DumpFormatError(f"{atoms.where()}: no atom of types {','.join(map(str, cfg.types))} in this snapshot")
    x = _coords(atoms, 0)
    z = _coords(atoms, 2)
    sign = np.ones(atoms.n)
    if cfg.half:  # fold x -> x_mid + |x - x_mid|, v_y antisymmetric
        sign = np.where(x < setup.x_mid, -1.0, 1.0)
        x = setup.x_mid + np.abs(x - setup.x_mid)
    ok = _inside(grid, x, z)
    if not ok.any():
        raise DumpFormatError(f"{atoms.where()}: no particle centre lies in the grid x [{grid.x_lo:g}, "
                              f"{grid.x_hi:g}], z [{grid.z_lo:g}, {grid.z_hi:g}] (the {atoms.n} centres span "
                              f"x [{x.min():g}, {x.max():g}], z [{z.min():g}, {z.max():g}]): check --xlim / --zlim")
    return x, z, sign, ok


def _inside(grid: Grid, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    ok = np.ones(x.shape, dtype=bool)
    if not grid.periodic_x:
        ok &= (x >= grid.x_lo) & (x <= grid.x_hi)
    if not grid.periodic_z:
        ok &= (z >= grid.z_lo) & (z <= grid.z_hi)
    return ok


def _clip_edges(grid: Grid, x: np.ndarray, z: np.ndarray):
    """Points exactly on the upper edge go to the last cell."""
    return (np.minimum(x, np.nextafter(grid.x_hi, grid.x_lo)) if not grid.periodic_x else x,
            np.minimum(z, np.nextafter(grid.z_hi, grid.z_lo)) if not grid.periodic_z else z)


def _subtract_pair_bridges(centre: np.ndarray, atoms: Snapshot, bridges: Snapshot, br: Bridges,
                           keep: np.ndarray, strict: bool) -> np.ndarray:
    """centre -= 0.5 V_b at both ends of every kept bridge (share -> wall-bridge liquid).

    Returns the bridges to deposit: those with both ends among the atoms.  strict: an end
    that is not among the atoms is an error (with --types such bridges are left out, their
    halves staying in the shares at the particle centres, so the total stays exact)."""
    ids = atoms.column("id").astype(np.int64)
    order = np.argsort(ids)
    sorted_ids = ids[order]
    found = []
    for end in (br.id_i, br.id_j):
        pos = np.clip(np.searchsorted(sorted_ids, end), 0, max(len(ids) - 1, 0))
        ok = sorted_ids[pos] == end if len(ids) else np.zeros(end.shape, bool)
        if strict and np.any(keep & ~ok):
            bad = end[keep & ~ok][0]
            raise DumpFormatError(f"{bridges.where()}: bridge of atom id {int(bad)} which is not in {atoms.where()}")
        found.append((pos, ok))
    both = found[0][1] & found[1][1] & keep
    for pos, _ in found:
        np.add.at(centre, order[pos[both]], -0.5 * br.volume[both])
    return both


#: the share-vs-bridges tolerance, relative to the snapshot's largest share: the dumps' 15-digit
#: text and the sums of a few halves differ by ~1e-15 of it (5e-15 on the tiny scene's dumps)
SHARE_RTOL = 1e-9


def check_bridge_pairs(bridges: Snapshot, br: Bridges) -> None:
    """No pair of particles is listed twice (rows i-j and j-i are the same pair; LIGGGHTS lists each
    contact once, on any number of ranks): a duplicated row would count its liquid twice in
    Q_bridge (docs/coarse_graining.md, "Checks")."""
    if br.id_i.size < 2:
        return
    pairs = np.stack([np.minimum(br.id_i, br.id_j), np.maximum(br.id_i, br.id_j)], axis=1)
    uniq, inverse, counts = np.unique(pairs, axis=0, return_inverse=True, return_counts=True)
    if uniq.shape[0] != pairs.shape[0]:
        dup = int(np.flatnonzero(counts > 1)[0])
        rows = np.flatnonzero(inverse.ravel() == dup)
        i, j = uniq[dup]
        raise DumpFormatError(f"{bridges.row_where(int(rows[1]))}: the contact of atoms {int(i)} and {int(j)} is listed "
                              f"again (first at {bridges.row_where(int(rows[0])).rsplit(', ', 1)[-1]}; "
                              f"{int(pairs.shape[0] - uniq.shape[0])} duplicated rows in this snapshot): a damaged "
                              "or concatenated bridge dump, whose liquid would count twice")


def check_shares(atoms: Snapshot, bridges: Snapshot, share: np.ndarray, wall_part: np.ndarray,
                 cfg: CGConfig) -> None:
    """The atoms' liquid-bridge shares against the bridge volumes: a share holds half of each of
    its pair bridges plus its wall bridges (>= 0), so a share smaller than half its pair bridges
    is a contradiction, and for a run without wall bridges (RunExpectation.wall_bridges False)
    so is any other difference."""
    tol = SHARE_RTOL * max(float(np.abs(share).max(initial=0.0)), 1e-300)
    low = wall_part < -tol
    if low.any():
        k = int(np.flatnonzero(low)[0])
        raise DumpFormatError(f"{bridges.where()}: liquid-bridge share smaller than half its pair bridges for "
                              f"{int(low.sum())} atoms (first: atom id {_atom_id(atoms, k)}, share "
                              f"{share[k]:.6g} m^3, half its bridges {share[k] - wall_part[k]:.6g} m^3): the bridges "
                              f"do not belong to these atoms ({atoms.where()})")
    exp = cfg.expect
    if exp is not None and exp.wall_bridges is False and cfg.types is None:   # --types: the bridges to the
        off = np.abs(wall_part) > tol                                         # other types stay in the shares
        if off.any():
            k = int(np.flatnonzero(off)[0])
            raise DumpFormatError(f"{bridges.where()}: bridge volumes disagree with the atoms' shares for "
                                  f"{int(off.sum())} atoms (first: atom id {_atom_id(atoms, k)}, share "
                                  f"{share[k]:.6g} m^3, half its bridges {share[k] - wall_part[k]:.6g} m^3); "
                                  f"{exp.source} has no wall bridges, so each share is half its pair bridges: "
                                  "the bridges do not belong to these atoms, or the dump is damaged")


def _atom_id(atoms: Snapshot, k: int) -> str:
    return str(int(atoms.column("id")[k])) if atoms.has("id") else f"of row {k + 1}"


def snapshot_sums(atoms: Snapshot, bridges: Snapshot | None, setup: Setup, cfg: CGConfig):
    """Fields (dict name -> (nz, nx)) and scalar totals (dict) of one snapshot.

    Q = Q_film + Q_bridge.  Q_film: film volumes at the particle centres.  Q_bridge: each
    pair bridge V_b spread along its branch vector (n_gl Gauss-Legendre points), plus, per
    particle, the wall-bridge liquid share_i - 0.5 sum_j V_b(ij) at its centre (the share
    column holds half of each pair bridge + all of each wall bridge); without a bridge dump
    the share is put at the centre.  Hence sum(Q) * cell volume = sum(film + share) exactly
    when every particle is inside the domain.
    """
    grid = setup.grid
    check_snapshot(atoms, setup, cfg, bridges is not None)
    if cfg.types is not None:
        atoms = select_types(atoms, cfg.types)
    x, z, sign, ok = _in_grid(atoms, setup, cfg)
    radius = _radius(atoms)
    mass = _mass(atoms, radius)
    vy = atoms.column("vy")
    n = atoms.n
    film = atoms.column(cfg.film_column) if cfg.film_column in setup.liquid_columns else np.zeros(n)
    share = atoms.column(cfg.share_column) if cfg.share_column in setup.liquid_columns else None
    centre_bridge = np.zeros(n) if share is None else share.copy()
    scal = dict.fromkeys(SCALARS, 0.0)
    scal["n_atoms"] = float(n)
    scal["film_total"] = float(film.sum())
    scal["share_total"] = float(share.sum()) if share is not None else 0.0
    scal["mass_total"] = float(mass.sum())
    bpts = np.zeros((0, 3))
    bvol = np.zeros(0)
    if bridges is not None:
        br = read_bridges(bridges, cfg.bridge_columns, pos_tol=setup.pos_tol)
        keep = br.volume != 0.0
        check_bridge_pairs(bridges, br)
        if share is not None and keep.any():
            keep &= _subtract_pair_bridges(centre_bridge, atoms, bridges, br, keep, strict=cfg.types is None)
            scal["wall_bridge_total"] = float(centre_bridge.sum())
            check_shares(atoms, bridges, share, centre_bridge, cfg)
        scal["n_bridges"] = float(np.count_nonzero(keep))
        scal["bridge_total"] = float(br.volume[keep].sum())
        bpts, bvol = gauss_legendre_points(Bridges(br.pos_i[keep], br.pos_j[keep], br.id_i[keep],
                                                   br.id_j[keep], br.volume[keep]), cfg.n_gl)
    liquid = film + centre_bridge
    scal["liquid_total"] = float(liquid.sum() + bvol.sum())
    check_liquid_total(atoms, scal["liquid_total"], cfg)

    bx, bz = bpts[:, 0], bpts[:, 2]
    if cfg.half:  # the same fold as the centres' (_in_grid)
        bx = setup.x_mid + np.abs(bx - setup.x_mid)
    bok = _inside(grid, bx, bz)
    x, z = _clip_edges(grid, x[ok], z[ok])
    bx, bz = _clip_edges(grid, bx[bok], bz[bok])
    volume = (4.0 / 3.0) * np.pi * radius ** 3
    vals = np.stack([film, centre_bridge, volume, mass, mass * vy * sign], axis=1)[ok]
    F = deposit(x, z, vals, grid, setup.width, cfg.cut, wall=cfg.wall)
    out = {"Q_film": F[0], "Q_bridge": F[1], "solid_fraction": F[2], "rho": F[3], "py": F[4]}
    if bvol.size:
        out["Q_bridge"] = out["Q_bridge"] + deposit(bx, bz, bvol[bok], grid, setup.width, cfg.cut, wall=cfg.wall)[0]
    out[COUNT_FIELD] = cell_counts(x, z, grid).astype(float)
    scal["liquid_in_domain"] = float(vals[:, 0].sum() + vals[:, 1].sum() + bvol[bok].sum())
    return out, scal
