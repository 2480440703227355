# SPDX-License-Identifier: GPL-2.0-or-later
"""Synthetic LIGGGHTS-format dumps with known content, for the coarse-graining tests."""
from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np

ATOM_COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "mass",
                "f_liquidFilmVolume", "f_liquidBridgeShare"]


def snapshot_text(step: int, box, cols: dict[str, np.ndarray], kind: str = "atoms",
                  flags=("pp", "pp", "ff")) -> str:
    names = list(cols)
    n = len(next(iter(cols.values()))) if cols else 0
    head = "ATOMS" if kind == "atoms" else "ENTRIES"
    count = "ATOMS" if kind == "atoms" else "ENTRIES"
    lines = ["ITEM: TIMESTEP", str(step), f"ITEM: NUMBER OF {count}", str(n),
             f"ITEM: BOX BOUNDS {' '.join(flags)}"]
    lines += [f"{lo!r} {hi!r}" for lo, hi in box]
    lines.append(f"ITEM: {head} " + " ".join(names) + " ")
    if n:
        arr = np.column_stack([np.asarray(cols[k], dtype=float) for k in names])
        intcols = {k for k in names if k in ("id", "type")}
        for row in arr:
            lines.append(" ".join(str(int(v)) if names[j] in intcols else repr(float(v))
                                  for j, v in enumerate(row)) + " ")
    return "\n".join(lines) + "\n"


def write(path, text: str) -> Path:
    path = Path(path)
    if path.suffix == ".gz":
        with gzip.open(path, "wt") as fh:
            fh.write(text)
    else:
        path.write_text(text)
    return path


def atoms_cols(x, y, z, vy=None, radius=0.5e-3, density=2000.0, film=0.0, share=0.0, ids=None, types=1):
    n = len(x)
    r = np.broadcast_to(np.asarray(radius, float), (n,)).copy()
    return {
        "id": np.arange(1, n + 1) if ids is None else ids,
        "type": np.broadcast_to(types, (n,)),
        "x": x, "y": y, "z": z,
        "vx": np.zeros(n), "vy": np.zeros(n) if vy is None else vy, "vz": np.zeros(n),
        "radius": r, "mass": density * 4.0 / 3.0 * np.pi * r ** 3,
        "f_liquidFilmVolume": np.broadcast_to(np.asarray(film, float), (n,)),
        "f_liquidBridgeShare": np.broadcast_to(np.asarray(share, float), (n,)),
    }


def lattice(box, spacing, margin=0.0, jitter=0.0, rng=None):
    """Simple cubic lattice filling the box (cell-centred), optionally jittered."""
    axes = [np.arange(lo + margin + spacing / 2, hi - margin, spacing) for lo, hi in box]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    if jitter and rng is not None:
        pts += rng.uniform(-jitter, jitter, pts.shape)
    return pts


def snapshot(cols: dict, box, periodic=(True, True, False), step=0, kind="atoms", path="<memory>"):
    """A coarse_grain Snapshot straight from arrays (no file)."""
    from coarse_grain.dump_reader import Snapshot

    names = list(cols)
    n = len(next(iter(cols.values())))
    data = np.column_stack([np.broadcast_to(np.asarray(cols[k], float), (n,)) for k in names]) \
        if n else np.zeros((0, len(names)))
    return Snapshot(path, step, np.asarray(box, float), tuple(periodic), names, data, kind, 1)


def bridge_cols(pos_i, pos_j, id_i, id_j, vb):
    """`dump local` columns of pair/gran/local pos id history (history[0] = V_b)."""
    pos_i, pos_j = np.atleast_2d(pos_i), np.atleast_2d(pos_j)
    n = len(pos_i)
    cols = {f"c_b[{k + 1}]": pos_i[:, k] for k in range(3)}
    cols.update({f"c_b[{k + 4}]": pos_j[:, k] for k in range(3)})
    cols["c_b[7]"] = np.asarray(id_i, float)
    cols["c_b[8]"] = np.asarray(id_j, float)
    cols["c_b[9]"] = np.zeros(n)
    cols["c_b[10]"] = np.asarray(vb, float)
    return cols
