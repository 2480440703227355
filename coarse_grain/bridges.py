# SPDX-License-Identifier: GPL-2.0-or-later
"""Liquid bridges from a `dump local` of `compute pair/gran/local pos id history`.

Columns are found by a declared column map (1-based, as LIGGGHTS numbers c_ID[k]); the
default is the wetshear dump: pos_i (1-3), pos_j (4-6), id_i (7), id_j (8), periodic
flag (9), bridge volume V_b (10, the first history value, m^3).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coarse_grain.checks import check_bridge_values
from coarse_grain.dump_reader import DumpFormatError, Snapshot

KEYS = ("xi", "yi", "zi", "xj", "yj", "zj", "idi", "idj", "vb")
DEFAULT_COLUMNS = {"xi": 1, "yi": 2, "zi": 3, "xj": 4, "yj": 5, "zj": 6, "idi": 7, "idj": 8, "vb": 10}


@dataclass(frozen=True)
class BridgeColumns:
    """1-based column numbers of the bridge quantities in the `dump local` rows."""

    xi: int = 1
    yi: int = 2
    zi: int = 3
    xj: int = 4
    yj: int = 5
    zj: int = 6
    idi: int = 7
    idj: int = 8
    vb: int = 10

    @classmethod
    def parse(cls, spec: str | None) -> "BridgeColumns":
        """'xi=1,yi=2,...,vb=10' (any subset; the rest keep their defaults)."""
        cols = dict(DEFAULT_COLUMNS)
        for item in (spec or "").split(","):
            item = item.strip()
            if not item:
                continue
            key, _, val = item.partition("=")
            key = key.strip()
            if key not in KEYS:
                raise ValueError(f"--bridge-columns: unknown key '{key}' (known: {', '.join(KEYS)})")
            try:
                num = int(val)
            except ValueError:
                raise ValueError(f"--bridge-columns: column of '{key}' must be an integer, got '{val}'") from None
            if num < 1:
                raise ValueError(f"--bridge-columns: column of '{key}' must be >= 1 (1-based), got {num}")
            cols[key] = num
        return cls(**cols)

    def max_column(self) -> int:
        return max(getattr(self, k) for k in KEYS)


@dataclass
class Bridges:
    """Pair bridges of one snapshot: positions (n, 3) of both ends (j unwrapped to the
    periodic image nearest to i), particle ids, and volume V_b (n)."""

    pos_i: np.ndarray
    pos_j: np.ndarray
    id_i: np.ndarray
    id_j: np.ndarray
    volume: np.ndarray


def read_bridges(snap: Snapshot, cols: BridgeColumns, pos_tol: float | None = None) -> Bridges:
    """Bridges of a `dump local` snapshot, branch vectors taken the short way across
    every periodic boundary of the snapshot's box.  Every mapped value is checked first
    (coarse_grain.checks): positions finite and, with ``pos_tol`` (m), inside the box up
    to the periodic wrap; ids integers; V_b finite and >= 0."""
    ncol = len(snap.columns)
    if snap.kind != "entries":
        raise DumpFormatError(f"{snap.where()}: a per-atom dump (ITEM: ATOMS), not a `dump local` of bridges")
    if cols.max_column() > ncol:
        raise DumpFormatError(f"{snap.where()}: bridge column map needs column {cols.max_column()} "
                              f"but the dump has {ncol} columns ({' '.join(snap.columns)})")
    check_bridge_values(snap, {k: getattr(cols, k) - 1 for k in KEYS}, pos_tol)
    d = snap.data
    get = lambda key: d[:, getattr(cols, key) - 1]  # noqa: E731
    pos_i = np.stack([get("xi"), get("yi"), get("zi")], axis=1)
    pos_j = np.stack([get("xj"), get("yj"), get("zj")], axis=1)
    pos_j = unwrap(pos_i, pos_j, snap.box, snap.periodic)
    return Bridges(pos_i, pos_j, get("idi").astype(np.int64), get("idj").astype(np.int64), get("vb").copy())


def unwrap(pos_i: np.ndarray, pos_j: np.ndarray, box: np.ndarray, periodic) -> np.ndarray:
    """pos_j moved by whole box lengths along periodic axes so that |pos_j - pos_i| <= L/2."""
    pos_j = pos_j.copy()
    for k in range(3):
        if periodic[k]:
            length = box[k, 1] - box[k, 0]
            branch = pos_j[:, k] - pos_i[:, k]
            pos_j[:, k] -= length * np.round(branch / length)
    return pos_j


def gauss_legendre_points(b: Bridges, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (n * n_points, 3) and volumes along each branch vector for the line integral
    psi_ij = int_0^1 Phi(r - r_i - s (r_j - r_i)) ds of docs/model.md §4."""
    nodes, weights = np.polynomial.legendre.leggauss(n_points)
    s = 0.5 * (nodes + 1.0)  # on [0, 1]
    wts = 0.5 * weights      # sums to 1
    branch = b.pos_j - b.pos_i
    pts = b.pos_i[:, None, :] + s[None, :, None] * branch[:, None, :]
    vol = b.volume[:, None] * wts[None, :]
    return pts.reshape(-1, 3), vol.reshape(-1)
