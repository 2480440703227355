# SPDX-License-Identifier: GPL-2.0-or-later
"""The shipped copy of a run's coarse-grained fields: float32, gzip-compressed HDF5.

Every (nt, nz, nx) field is stored as float32 (7 significant digits: the CG noise of Q is a
few per cent, and every fitted number is re-derived from the float32 copy and checked against
the float64 original, workflow.reference.rederive), gzip level 9 with the shuffle filter, one
chunk per window; the axes, times, steps, scalars and the wet-contact group stay as they are.
The file keeps the schema of coarse_grain.hdf5 (read_fields reads it unchanged).  Absolute
paths in its attributes (the dump file names) are made portable.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workflow.atomic import atomic_path, dumps

FIELD_DTYPE = np.float32
COMPRESSION = {"compression": "gzip", "compression_opts": 9, "shuffle": True}


def _portable_attr(val, portable):
    if isinstance(val, bytes):
        val = val.decode()
    if isinstance(val, str) and val[:1] in "[{":
        try:
            return dumps(portable(json.loads(val)))
        except json.JSONDecodeError:
            return val
    return portable(val) if isinstance(val, str) else val


def write_shipped_fields(src: Path, dst: Path, portable=lambda v: v) -> dict:
    """Copy ``src`` (a `wetshear cg` file) to ``dst`` with float32 fields; returns
    {"fields": [...], "float32": [...], "shape": [nt, nz, nx], "bytes_in": n, "bytes_out": n}."""
    import h5py

    f32 = []
    with atomic_path(dst) as tmp:
        with h5py.File(src, "r") as fi, h5py.File(tmp, "w") as fo:
            for k, v in fi.attrs.items():
                fo.attrs[k] = _portable_attr(v, portable)
            fo.attrs["shipped_dtype"] = "float32 fields (nt, nz, nx); axes, times, scalars as written"
            shape = None
            for name, obj in fi.items():
                if isinstance(obj, h5py.Dataset) and obj.ndim == 3 and obj.dtype.kind == "f":
                    shape = list(obj.shape)
                    d = fo.create_dataset(name, data=obj[()].astype(FIELD_DTYPE), chunks=(1,) + obj.shape[1:],
                                          **COMPRESSION)
                    f32.append(name)
                else:
                    fi.copy(obj, fo, name=name)
                    d = fo[name]
                for k, v in obj.attrs.items():
                    d.attrs[k] = _portable_attr(v, portable)
    with h5py.File(dst, "r") as f:
        fields = json.loads(f.attrs.get("fields", "[]"))
    return {"fields": fields, "float32": f32, "shape": shape, "bytes_in": Path(src).stat().st_size,
            "bytes_out": Path(dst).stat().st_size}
