"""HDF5 file of coarse-grained fields (schema in docs/coarse_graining.md) and its XDMF twin.

/x (nx), /z (nz) cell centres; /t (nt) window centre times; /step (nt) window centre
timesteps; /NAME (nt, nz, nx) for the fields Q, Q_film, Q_bridge, solid_fraction, rho, py,
vy, shear_rate, count (each with a "units" attribute); /scalars/NAME (nt) per-window
totals; root attributes: schema, kernel_width, window, units, sources, grid, ... (lists and
dicts stored as JSON strings; "fields" lists the field datasets).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from coarse_grain.result import FIELD_UNITS, CGFields

SCHEMA = "wetshear-cg/1"


def _atomic_target(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def write_fields(path: str | os.PathLike, cg: CGFields, xdmf: bool = True, compress: bool = False) -> Path:
    """Write ``cg`` to ``path`` atomically (tmp + rename); also PATH.xdmf unless xdmf=False.

    compress: gzip (level 1, shuffle) the fields; measured on the tiny scene it saves ~35 %
    of the size at ~30x the write time (doubles compress poorly), hence off by default."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _atomic_target(path)
    try:
        with h5py.File(tmp, "w") as h5:
            h5.attrs["schema"] = SCHEMA
            for key, val in cg.attrs.items():
                h5.attrs[key] = json.dumps(val) if isinstance(val, (list, dict, tuple)) else val
            h5.create_dataset("x", data=cg.x).attrs["units"] = "m"
            h5.create_dataset("z", data=cg.z).attrs["units"] = "m"
            h5.create_dataset("t", data=cg.t).attrs["units"] = cg.attrs.get("t_unit", "s")
            h5.create_dataset("step", data=cg.step).attrs["units"] = "timestep"
            h5.attrs["fields"] = json.dumps(list(cg.fields))
            for name, arr in cg.fields.items():
                opts = dict(compression="gzip", compression_opts=1, shuffle=True) if compress else {}
                ds = h5.create_dataset(name, data=arr, chunks=(1,) + arr.shape[1:], **opts)
                ds.attrs["units"] = FIELD_UNITS.get(name, "")
            sgrp = h5.create_group("scalars")
            for name, arr in cg.scalars.items():
                sgrp.create_dataset(name, data=arr)
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
    if xdmf:
        write_xdmf(path, cg)
    return path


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
        return CGFields(x=h5["x"][()], z=h5["z"][()], t=h5["t"][()], step=h5["step"][()],
                        fields=fields, scalars=scalars, attrs=attrs)


def write_xdmf(h5_path: str | os.PathLike, cg: CGFields) -> Path:
    """An XDMF 3 file next to the HDF5 one (same stem) so ParaView opens the fields over time.

    Each window is a 2DCoRectMesh (z, x) grid; attributes are hyperslabs of /NAME.
    """
    h5_path = Path(h5_path)
    out = h5_path.with_suffix(".xdmf")
    nt, nz, nx = cg.fields["Q"].shape
    dx, dz = cg.dx, cg.dz
    x0, z0 = float(cg.x[0]), float(cg.z[0])
    lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', " <Domain>",
             '  <Grid Name="cg" GridType="Collection" CollectionType="Temporal">']
    for it in range(nt):
        lines += [f'   <Grid Name="window{it}" GridType="Uniform">',
                  f'    <Time Value="{float(cg.t[it])!r}"/>',
                  f'    <Topology TopologyType="2DCoRectMesh" Dimensions="{nz} {nx}"/>',
                  '    <Geometry GeometryType="ORIGIN_DXDY">',
                  f'     <DataItem Dimensions="2" Format="XML">{z0!r} {x0!r}</DataItem>',
                  f'     <DataItem Dimensions="2" Format="XML">{dz!r} {dx!r}</DataItem>',
                  "    </Geometry>"]
        for name in cg.fields:
            lines += [f'    <Attribute Name="{name}" AttributeType="Scalar" Center="Node">',
                      f'     <DataItem ItemType="HyperSlab" Dimensions="{nz} {nx}" Type="HyperSlab">',
                      f'      <DataItem Dimensions="3 3" Format="XML">{it} 0 0 1 1 1 1 {nz} {nx}</DataItem>',
                      f'      <DataItem Dimensions="{nt} {nz} {nx}" NumberType="Float" Precision="8" '
                      f'Format="HDF">{h5_path.name}:/{name}</DataItem>',
                      "     </DataItem>", "    </Attribute>"]
        lines.append("   </Grid>")
    lines += ["  </Grid>", " </Domain>", "</Xdmf>", ""]
    tmp = _atomic_target(out)
    tmp.write_text("\n".join(lines))
    os.replace(tmp, out)
    return out
