# SPDX-License-Identifier: GPL-2.0-or-later
"""HDF5 file of coarse-grained fields (schema in docs/coarse_graining.md) and its XDMF twin.

/x (nx), /z (nz) cell centres; /t (nt) window centre times; /step (nt) window centre
timesteps; /NAME (nt, nz, nx) for the fields Q, Q_film, Q_bridge, solid_fraction, rho, py,
vy, shear_rate, count (each with a "units" attribute); /scalars/NAME (nt) per-window
totals; root attributes: schema, kernel_width, window, units, sources, grid, ... (lists and
dicts stored as JSON strings; "fields" lists the field datasets).  Optional /contacts group:
the wet-contact numbers per height of coarse_grain.contacts (z_edges (nb + 1), n_particles,
n_wet_ends, N_c (nb), steps; attribute "types").
"""
from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path

import h5py
import numpy as np

from coarse_grain.contacts import ContactProfile
from coarse_grain.checks import conservation_error
from coarse_grain.result import FIELD_UNITS, CGFields

SCHEMA = "wetshear-cg/1"


class WriteError(OSError):
    """The fields could not be written (a full disk, a quota, a file size limit, a read-only
    folder); the message names the file, and the temporary file is gone."""


def _write_error(path: Path, exc: BaseException) -> WriteError:
    """One line for a failed write of ``path`` (HDF5's messages span several lines: the reason is
    the errno they carry)."""
    import re

    code = getattr(exc, "errno", None)
    if not isinstance(code, int):
        m = re.search(r"errno = (\d+),", str(exc))
        code = int(m.group(1)) if m else None
    reason = os.strerror(code) if code else (" ".join(str(exc).split())[:160] or type(exc).__name__)
    err = WriteError(f"{path}: cannot write the fields ({reason}); nothing was written (free some space, "
                     "or give --out on another file system)")
    err.errno = code
    return err


def _atomic_target(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


class FieldWriter:
    """Incremental writer of a CG file: windows are appended as they come (resizable
    datasets, one chunk per window), so memory does not grow with the run; ``close``
    writes x, z, the attributes and renames the temporary file onto ``path`` (+ XDMF).

    Also a sink for coarse_grain.pipeline.coarse_grain: writer(k, fields, scalars, steps).
    """

    def __init__(self, path: str | os.PathLike, nz: int, nx: int, cell_volume: float, window_time,
                 compress: bool = False):
        self.path = Path(path)
        self.tmp = _atomic_target(self.path)
        self.h5 = None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # no chunk cache: every window is written when it is appended, so that a full disk is an
            # error of that write (OSError), not of HDF5's deferred flushes at exit (tracebacks from
            # its object destructors, then a crash); a window is whole chunks, so nothing is re-read
            self.h5 = h5py.File(self.tmp, "w", rdcc_nbytes=0)
            for name in ("t", "step"):
                self.h5.create_dataset(name, shape=(0,), maxshape=(None,), dtype=float, chunks=(1024,))
            self.h5.create_group("scalars")
        except (OSError, RuntimeError) as exc:
            self.abort()
            raise _write_error(self.path, exc) from None
        self.nz, self.nx, self.cell_volume = nz, nx, cell_volume
        self.window_time = window_time
        self.opts = dict(compression="gzip", compression_opts=1, shuffle=True) if compress else {}
        self.nt = 0
        self.names: list[str] = []
        self.max_rel_error = 0.0  # max over windows of |int Q - liquid_in_domain| / liquid_in_domain (0 if dry)

    def __call__(self, k, fields, scalars, steps) -> None:
        self.append(fields, scalars, self.window_time(steps))

    @contextlib.contextmanager
    def _writing(self):
        """HDF5 write errors -> WriteError, with the temporary file removed."""
        try:
            yield
        except (OSError, RuntimeError) as exc:
            if isinstance(exc, WriteError):
                raise
            self.abort()
            raise _write_error(self.path, exc) from None

    def append(self, fields: dict, scalars: dict, t_step: tuple[float, float]) -> None:
        n = self.nt
        if "Q" in fields and "liquid_in_domain" in scalars:  # an error if not conserved (or NaN)
            rel = conservation_error(float(np.sum(fields["Q"])) * self.cell_volume,
                                     float(scalars["liquid_in_domain"]), f"{self.path}: window {n}")
            self.max_rel_error = max(self.max_rel_error, rel)
        with self._writing():
            self._append(fields, scalars, t_step)

    def _append(self, fields: dict, scalars: dict, t_step: tuple[float, float]) -> None:
        h5, n = self.h5, self.nt
        if not self.names:
            self.names = list(fields)
            for name in self.names:
                h5.create_dataset(name, shape=(0, self.nz, self.nx), maxshape=(None, self.nz, self.nx),
                                  dtype=float, chunks=(1, self.nz, self.nx), **self.opts)
                h5[name].attrs["units"] = FIELD_UNITS.get(name, "")
            for name in scalars:
                h5["scalars"].create_dataset(name, shape=(0,), maxshape=(None,), dtype=float, chunks=(1024,))
        for name in self.names:
            h5[name].resize(n + 1, axis=0)
            h5[name][n] = fields[name]
        for name, val in scalars.items():
            ds = h5["scalars"][name]
            ds.resize(n + 1, axis=0)
            ds[n] = val
        for name, val in zip(("t", "step"), t_step):
            h5[name].resize(n + 1, axis=0)
            h5[name][n] = val
        self.nt = n + 1

    def add_contacts(self, prof: ContactProfile) -> None:
        """Store the wet-contact numbers per height (/contacts) with the fields."""
        with self._writing():
            write_contacts(self.h5, prof)

    def close(self, x: np.ndarray, z: np.ndarray, attrs: dict, xdmf: bool = True) -> Path:
        """Finish the file and rename it (and its XDMF twin, written first) onto their names; on a
        write error (WriteError) neither is renamed and both temporary files are removed."""
        with self._writing():
            h5 = self.h5
            h5.attrs["schema"] = SCHEMA
            for key, val in attrs.items():
                h5.attrs[key] = json.dumps(val, allow_nan=False) if isinstance(val, (list, dict, tuple)) else val
            h5.attrs["fields"] = json.dumps(self.names, allow_nan=False)
            h5.create_dataset("x", data=x).attrs["units"] = "m"
            h5.create_dataset("z", data=z).attrs["units"] = "m"
            h5["t"].attrs["units"] = attrs.get("t_unit", "s")
            h5["step"].attrs["units"] = "timestep"
            t = h5["t"][()]
            h5.flush()
            self.h5 = None
            h5.close()
        xtmp = None
        try:
            if xdmf:
                xtmp = _xdmf_tmp(self.path, self.names, t, len(z), len(x), float(x[0]), float(z[0]),
                                 float(attrs["dx"]), float(attrs["dz"]))
                os.replace(xtmp, self.path.with_suffix(".xdmf"))
            os.replace(self.tmp, self.path)
        except OSError as exc:
            for f in (xtmp, self.tmp):
                if f is not None:
                    with contextlib.suppress(OSError):
                        os.unlink(f)
            raise _write_error(self.path.with_suffix(".xdmf") if xtmp is None and xdmf else self.path, exc) from None
        return self.path

    def abort(self) -> None:
        """Close and remove the temporary file (also after a failed write: errors closing it are
        the write's, already reported)."""
        h5, self.h5 = self.h5, None
        try:
            if h5 is not None:
                with contextlib.suppress(Exception):
                    h5.close()
        finally:
            with contextlib.suppress(FileNotFoundError):
                self.tmp.unlink()


def write_fields(path: str | os.PathLike, cg: CGFields, xdmf: bool = True, compress: bool = False) -> Path:
    """Write an in-memory ``cg`` to ``path`` atomically (tmp + rename); also PATH.xdmf.

    compress: gzip (level 1, shuffle) the fields; measured on the tiny scene it saves ~35 %
    of the size at ~30x the write time (doubles compress poorly), hence off by default."""
    nt, nz, nx = next(iter(cg.fields.values())).shape
    w = FieldWriter(path, nz, nx, cg.dx * cg.dz * cg.length_y, window_time=None, compress=compress)
    try:
        for it in range(nt):
            w.append({k: v[it] for k, v in cg.fields.items()}, {k: v[it] for k, v in cg.scalars.items()},
                     (float(cg.t[it]), float(cg.step[it])))
    except BaseException:
        w.abort()
        raise
    return w.close(cg.x, cg.z, cg.attrs, xdmf=xdmf)


def check_numbers(path, name: str, data: np.ndarray) -> None:
    """ValueError unless dataset ``name`` holds numbers (not strings, objects or compounds)."""
    if not (np.issubdtype(data.dtype, np.number) or np.issubdtype(data.dtype, np.bool_)):
        raise ValueError(f"{path}: dataset {name} holds values of type {data.dtype} (e.g. text), not numbers")


def check_axis(path, name: str, v: np.ndarray, spacing=None) -> None:
    """ValueError unless the cell centres ``v`` of axis ``name`` are finite and increasing (with
    ``spacing``: evenly by it, to 1e-6): a reversed axis would mirror every field, and the
    analysis would read a migration out of the band as one into it."""
    check_numbers(path, name, v)
    if v.ndim != 1 or v.size < 2:
        raise ValueError(f"{path}: dataset {name} has shape {v.shape}, expected at least 2 cell centres")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{path}: dataset {name} holds non-finite values")
    d = np.diff(v.astype(float))
    if not np.all(d > 0):
        k = int(np.argmax(~(d > 0)))
        raise ValueError(f"{path}: dataset {name} is not increasing (cell {k + 1}: {float(v[k + 1])!r} after "
                         f"{float(v[k])!r}): "
                         "a reversed or damaged axis; coarse-grain the run again")
    if spacing is not None:
        try:
            h = float(spacing)
        except (TypeError, ValueError):
            raise ValueError(f"{path}: attribute d{name} = {spacing!r} is not a number") from None
        if not (math.isfinite(h) and h > 0 and np.all(np.abs(d - h) <= 1e-6 * h)):
            k = int(np.argmax(np.abs(d - h) > 1e-6 * h)) if math.isfinite(h) and h > 0 else 0
            raise ValueError(f"{path}: dataset {name} is not evenly spaced by its attribute d{name} = {h!r} "
                             f"(cell {k + 1}: spacing {float(d[k])!r}): a damaged axis; coarse-grain the run again")


def check_window(path, attrs) -> None:
    """ValueError unless the attribute ``window`` (snapshots per CG window), when present, is an
    integer >= 1."""
    if "window" not in attrs:
        return
    w = attrs["window"]
    if isinstance(w, np.generic):
        w = w.item()
    if isinstance(w, bytes):
        w = w.decode(errors="replace")
    try:
        ok = float(w) == int(float(w)) and int(float(w)) >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"{path}: attribute window = {w!r}: the snapshots per CG window must be an integer >= 1")


def read_fields(path: str | os.PathLike) -> CGFields:
    """Read a file written by :func:`write_fields`; a clear error if it is not one."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{path}: not an HDF5 file ({exc})") from None
    with h5:
        if h5.attrs.get("schema") != SCHEMA:
            raise ValueError(f"{path}: not a wetshear coarse-graining file (schema "
                             f"{h5.attrs.get('schema')!r}, expected {SCHEMA!r})")
        attrs = {}
        for key, val in h5.attrs.items():
            if isinstance(val, bytes):
                val = val.decode()
            if isinstance(val, str) and val[:1] in "[{":
                try:
                    val = json.loads(val)
                except json.JSONDecodeError:
                    pass
            elif isinstance(val, np.generic):
                val = val.item()
            attrs[key] = val
        names = attrs.get("fields") or []
        missing = [n for n in ["x", "z", "t", "step", "scalars"] + list(names) if n not in h5]
        if missing:
            raise ValueError(f"{path}: missing dataset(s) {', '.join(missing)}")
        fields = {name: h5[name][()] for name in names}
        scalars = {name: ds[()] for name, ds in h5["scalars"].items()}
        x, z, t, step = h5["x"][()], h5["z"][()], h5["t"][()], h5["step"][()]
    check_axis(path, "x", x, attrs.get("dx"))
    check_axis(path, "z", z, attrs.get("dz"))
    check_window(path, attrs)
    for name, data in [("t", t), *fields.items(), *((f"scalars/{k}", v) for k, v in scalars.items())]:
        check_numbers(path, name, data)
    return CGFields(x=x, z=z, t=t, step=step, fields=fields, scalars=scalars, attrs=attrs)


CONTACTS = "contacts"


def write_contacts(h5: h5py.File, prof: ContactProfile) -> None:
    """The /contacts group of an open CG file (see the module docstring)."""
    g = h5.create_group(CONTACTS)
    g.create_dataset("z_edges", data=prof.z_edges).attrs["units"] = "m (the dump's length unit)"
    g["n_particles"], g["n_wet_ends"] = prof.n_particles, prof.n_wet_ends
    g.create_dataset("N_c", data=prof.contact_number).attrs["units"] = "bridges per particle"
    g["steps"] = np.asarray(prof.steps, dtype=np.int64)
    g.attrs["types"] = json.dumps(list(prof.types), allow_nan=False)
    g.attrs["definition"] = ("N_c = n_wet_ends / n_particles per z slab, summed over the snapshots `steps`: "
                             "each bridge with V_b > 0 counts at both particles' heights, particles of "
                             "the atom types `types` only")


def read_contacts(path: str | os.PathLike) -> ContactProfile | None:
    """The /contacts group of a CG file, or None when the file has none (a dry run, or fields
    coarse-grained without the run's layout)."""
    with h5py.File(path, "r") as h5:
        if CONTACTS not in h5:
            return None
        g = h5[CONTACTS]
        missing = [k for k in ("z_edges", "n_particles", "n_wet_ends", "steps") if k not in g]
        if missing or "types" not in g.attrs:
            raise ValueError(f"{path}: group /{CONTACTS} lacks {', '.join(missing) or 'the types attribute'}")
        return ContactProfile(z_edges=g["z_edges"][()], n_particles=g["n_particles"][()],
                              n_wet_ends=g["n_wet_ends"][()], steps=[int(s) for s in g["steps"][()]],
                              types=tuple(json.loads(g.attrs["types"])))


def write_xdmf(h5_path: str | os.PathLike, cg: CGFields) -> Path:
    """An XDMF 3 file next to the HDF5 one (same stem) so ParaView opens the fields over time."""
    nt, nz, nx = next(iter(cg.fields.values())).shape
    return _write_xdmf(Path(h5_path), list(cg.fields), cg.t, nz, nx, float(cg.x[0]), float(cg.z[0]), cg.dx, cg.dz)


def _write_xdmf(h5_path: Path, names, t, nz: int, nx: int, x0: float, z0: float, dx: float, dz: float) -> Path:
    """Each window is a 2DCoRectMesh (z, x) grid; attributes are hyperslabs of /NAME."""
    out = h5_path.with_suffix(".xdmf")
    os.replace(_xdmf_tmp(h5_path, names, t, nz, nx, x0, z0, dx, dz), out)
    return out


def _xdmf_tmp(h5_path: Path, names, t, nz: int, nx: int, x0: float, z0: float, dx: float, dz: float) -> Path:
    """The XDMF text of :func:`_write_xdmf` in its temporary file (removed if the write fails)."""
    out = h5_path.with_suffix(".xdmf")
    nt = len(t)
    lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', " <Domain>",
             '  <Grid Name="cg" GridType="Collection" CollectionType="Temporal">']
    for it in range(nt):
        lines += [f'   <Grid Name="window{it}" GridType="Uniform">',
                  f'    <Time Value="{float(t[it])!r}"/>',
                  f'    <Topology TopologyType="2DCoRectMesh" Dimensions="{nz} {nx}"/>',
                  '    <Geometry GeometryType="ORIGIN_DXDY">',
                  f'     <DataItem Dimensions="2" Format="XML">{z0!r} {x0!r}</DataItem>',
                  f'     <DataItem Dimensions="2" Format="XML">{dz!r} {dx!r}</DataItem>',
                  "    </Geometry>"]
        for name in names:
            lines += [f'    <Attribute Name="{name}" AttributeType="Scalar" Center="Node">',
                      f'     <DataItem ItemType="HyperSlab" Dimensions="{nz} {nx}" Type="HyperSlab">',
                      f'      <DataItem Dimensions="3 3" Format="XML">{it} 0 0 1 1 1 1 {nz} {nx}</DataItem>',
                      f'      <DataItem Dimensions="{nt} {nz} {nx}" NumberType="Float" Precision="8" '
                      f'Format="HDF">{h5_path.name}:/{name}</DataItem>',
                      "     </DataItem>", "    </Attribute>"]
        lines.append("   </Grid>")
    lines += ["  </Grid>", " </Domain>", "</Xdmf>", ""]
    tmp = _atomic_target(out)
    try:
        tmp.write_text("\n".join(lines))
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return tmp


def write_gdot(path, x, z, gdot, attrs: dict) -> None:
    """The shear-rate file of `wetshear fit --gdot` (x, z above z0 in m, gdot in 1/s, attributes:
    coarse_grain.fits.shear_rate_record), atomically."""
    path = Path(path)
    tmp = _atomic_target(path)
    try:
        with h5py.File(tmp, "w") as h5:
            h5.create_dataset("x", data=x).attrs["units"] = "m"
            h5.create_dataset("z", data=z).attrs["units"] = "m (above z0)"
            h5.create_dataset("gdot", data=gdot).attrs["units"] = "1/s"
            h5.attrs.update(attrs)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def liquid_summary(path) -> dict:
    """The liquid of a written fields file, over its snapshots: mean total and in-grid liquid (m^3),
    the snapshot-weighted sum of the totals, the fraction of the liquid inside the grid (None
    when there is none) and the snapshot count."""
    with h5py.File(path, "r") as h5:
        sc = {k: h5["scalars"][k][()] for k in ("liquid_total", "liquid_in_domain", "n_snapshots")}
        wall = h5["scalars/wall_bridge_total"][()] if "scalars/wall_bridge_total" in h5 else None
    total = float(np.sum(sc["liquid_total"] * sc["n_snapshots"]))
    return {"liquid_total": float(np.mean(sc["liquid_total"])), "liquid_in_domain": float(np.mean(sc["liquid_in_domain"])),
            "liquid_snapshot_sum": total, "snapshots": int(sc["n_snapshots"].sum()),
            "liquid_in_grid_fraction": float(np.sum(sc["liquid_in_domain"] * sc["n_snapshots"])) / total if total else None,
            # the liquid of the shares beyond half their pair bridges (wall bridges; 0 in wetshear's scenes)
            "wall_bridge_fraction": float(np.sum(wall * sc["n_snapshots"])) / total if total and wall is not None
            else None,
            # the largest change of the windows' total liquid, relative to the first window's
            "liquid_change": float(np.max(np.abs(sc["liquid_total"] - sc["liquid_total"][0]))) / abs(float(
                sc["liquid_total"][0])) if sc["liquid_total"].size and sc["liquid_total"][0] else None}
