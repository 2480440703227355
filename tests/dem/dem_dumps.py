# SPDX-License-Identifier: GPL-2.0-or-later
"""Small readers for the DEM run outputs used by the tests in tests/dem (no LIGGGHTS mocks)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workflow.dem.deck import ATOM_COLUMNS, BRIDGE_COLUMNS, THERMO_COLUMNS
from workflow.layout import dumps_dir, run_json
from workflow.layout import thermo_file

COL = {name: k for k, name in enumerate(ATOM_COLUMNS)}
BCOL = {name: k for k, name in enumerate(BRIDGE_COLUMNS)}
TCOL = {name: k for k, name in enumerate(THERMO_COLUMNS)}


def run_info(run: Path) -> dict:
    return json.loads(run_json(run).read_text())


def atoms(run: Path, step: int) -> np.ndarray:
    """Rows of atoms.<step>.txt sorted by id (columns ATOM_COLUMNS)."""
    a = np.loadtxt(dumps_dir(run) / f"atoms.{step}.txt", skiprows=9, ndmin=2)
    return a[np.argsort(a[:, 0])]


def bridges(run: Path, step: int) -> np.ndarray:
    return np.loadtxt(dumps_dir(run) / f"bridges.{step}.txt", skiprows=9, ndmin=2)


def thermo(run: Path) -> np.ndarray:
    return np.loadtxt(thermo_file(run), ndmin=2)


def binned(x: np.ndarray, values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Mean of `values` in each x bin (NaN where empty)."""
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    s = np.bincount(idx[ok], values[ok], minlength=len(edges) - 1)
    n = np.bincount(idx[ok], minlength=len(edges) - 1)
    return np.where(n > 0, s / np.maximum(n, 1), np.nan)


def shear_profile(run: Path, n_blocks: int = 4, nbins: int = 10, top_fraction: float = 0.6):
    """v_y(x) / (V/2) near the top (z > top_fraction H_bed) over the second half of the shear.

    Returns bin centres / d_p, the mean profile, and the profile of each of n_blocks
    consecutive blocks of dumps (their scatter measures the noise, dumps being correlated).
    """
    info = run_info(run)
    d, L, V = info["d_p"], info["L"], info["V"]
    steps = info["dump_steps"]
    late = steps[len(steps) // 2:]
    late = late[: len(late) // n_blocks * n_blocks]
    edges = np.linspace(-0.5 * L, 0.5 * L, nbins + 1)
    prof = []
    for s in late:
        a = atoms(run, s)
        a = a[(a[:, COL["type"]] == 1) & (a[:, COL["z"]] > top_fraction * info["H_bed"])]
        prof.append(binned(a[:, COL["x"]], a[:, COL["vy"]], edges) / (0.5 * V))
    prof = np.array(prof)
    blocks = prof.reshape(n_blocks, -1, nbins).mean(axis=1)
    return 0.5 * (edges[1:] + edges[:-1]) / d, prof.mean(axis=0), blocks


def erf_centre(x: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Fit v = erf((x - x0) / W); return (x0, W) in the units of x."""
    from scipy.optimize import curve_fit
    from scipy.special import erf

    (x0, w), _ = curve_fit(lambda x, x0, w: erf((x - x0) / w), x, v, p0=(0.0, 2.0))
    return float(x0), float(abs(w))


def liquid_per_particle(a: np.ndarray) -> np.ndarray:
    """Film + bridge share of each row [m^3] (the liquid a particle carries)."""
    return a[:, COL["f_liquidFilmVolume"]] + a[:, COL["f_liquidBridgeShare"]]
