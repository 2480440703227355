# SPDX-License-Identifier: GPL-2.0-or-later
"""Benchmark of the coarse graining (make bench-cg): one snapshot -> fields, one core.

Target (issue 6): 10^4 particles and 2 x 10^4 bridges onto 400 x 100 cells in <= 0.2 s
per core.  Prints the time of one snapshot (best of a few repeats, one BLAS thread),
particles per second, and how the cost grows with N and with the grid; also the cost of
reading the same snapshot from a text dump.  Paper-like cell: d_p = 2.2 mm, L = 60 d_p,
bed 8 d_p high in a 10 d_p grid, kernel w = 1 d_p, 3 Gauss-Legendre points per bridge.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from coarse_grain.blas import single_thread  # noqa: E402
from coarse_grain.dump_reader import Snapshot, iter_file  # noqa: E402
from coarse_grain.fields import CGConfig, make_setup, snapshot_sums  # noqa: E402

D = 2.2e-3
L = 60 * D
H = 8 * D


def scene(n_atoms: int, n_bridges: int, seed: int = 0):
    """Random bed of n_atoms particles (solid fraction ~0.6) and n_bridges touching pairs."""
    rng = np.random.default_rng(seed)
    ly = n_atoms * (np.pi / 6 * D ** 3) / (0.6 * L * H)
    box = np.array([[-L / 2, L / 2], [0.0, ly], [0.0, 10 * D]])
    pos = np.column_stack([rng.uniform(-L / 2, L / 2, n_atoms), rng.uniform(0, ly, n_atoms),
                           rng.uniform(0.5 * D, H, n_atoms)])
    vy = 0.009 * np.tanh(pos[:, 0] / (4 * D)) + rng.normal(0, 1e-3, n_atoms)
    i = rng.integers(0, n_atoms, n_bridges)
    j = (i + 1 + rng.integers(0, n_atoms - 1, n_bridges)) % n_atoms
    vb = rng.uniform(1e-11, 8e-11, n_bridges)
    share = np.zeros(n_atoms)
    np.add.at(share, i, 0.5 * vb)
    np.add.at(share, j, 0.5 * vb)
    u = rng.normal(size=(n_bridges, 3))
    pj = pos[i] + D * u / np.linalg.norm(u, axis=1)[:, None]  # branch of one diameter
    pj[:, 0] = np.clip(pj[:, 0], -L / 2, L / 2)
    pj[:, 2] = np.clip(pj[:, 2], 0.0, 10 * D)
    acols = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "mass",
             "f_liquidFilmVolume", "f_liquidBridgeShare"]
    mass = 2000 * np.pi / 6 * D ** 3
    adata = np.column_stack([np.arange(1, n_atoms + 1), np.ones(n_atoms), pos, np.zeros(n_atoms), vy,
                             np.zeros(n_atoms), np.full(n_atoms, D / 2), np.full(n_atoms, mass),
                             np.full(n_atoms, 5e-11), share])
    bdata = np.column_stack([pos[i], pj, i + 1, j + 1, np.zeros(n_bridges), vb])
    periodic = (False, True, False)
    atoms = Snapshot("<bench>", 0, box, periodic, acols, adata, "atoms", 1)
    bridges = Snapshot("<bench>", 0, box, periodic, [f"c_b[{k}]" for k in range(1, 11)], bdata, "entries", 1)
    return atoms, bridges


def time_snapshot(atoms, bridges, nx, nz, repeats=3):
    cfg = CGConfig(width=D, nx=nx, nz=nz, zlim=(0.0, 10 * D))
    setup = make_setup(atoms, cfg)
    best = np.inf
    with single_thread():
        for _ in range(repeats):
            t0 = time.process_time()  # CPU time of this (single-threaded) process: per core
            fields, scal = snapshot_sums(atoms, bridges, setup, cfg)
            best = min(best, time.process_time() - t0)
    total = fields["Q_film"].sum() + fields["Q_bridge"].sum()
    rel = abs(total * setup.grid.cell_volume - scal["liquid_in_domain"]) / scal["liquid_in_domain"]
    return best, rel


def time_reading(atoms, bridges):
    """Write both snapshots as LIGGGHTS text and time reading + parsing them."""
    with tempfile.TemporaryDirectory() as d:
        paths = []
        for snap, name, head in ((atoms, "atoms.0.txt", "ATOMS"), (bridges, "bridges.0.txt", "ENTRIES")):
            p = os.path.join(d, name)
            with open(p, "w") as fh:
                fh.write(f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF {head}\n{snap.n}\nITEM: BOX BOUNDS ff pp ff\n")
                for lo, hi in snap.box:
                    fh.write(f"{lo:.15g} {hi:.15g}\n")
                fh.write(f"ITEM: {head} " + " ".join(snap.columns) + "\n")
                np.savetxt(fh, snap.data, fmt="%.15g")
            paths.append(p)
        best = np.inf
        for _ in range(3):
            t0 = time.process_time()
            for p in paths:
                for s in iter_file(p):
                    s.data
            best = min(best, time.process_time() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the target case")
    ap.add_argument("--json", type=Path, help="also write the results here (benchmarks/record.py)")
    args = ap.parse_args(argv)
    from record import BenchRecord
    rec = BenchRecord("cg")
    out = rec.results
    print(f"machine: {os.cpu_count()} cores (shared; numbers are noisy); CPU time of one process with one BLAS "
          "thread (= per core), best of 3")
    A = np.random.default_rng(0).random((600, 600))
    with single_thread():
        A @ A
        t0 = time.process_time()
        for _ in range(5):
            A @ A
        gf = 5 * 2 * 600 ** 3 / (time.process_time() - t0) / 1e9
    print(f"reference (machine state now): one-thread dgemm {gf:.1f} GFlop/s")
    atoms, bridges = scene(10_000, 20_000)
    t, rel = time_snapshot(atoms, bridges, 400, 100)
    verdict = "OK" if t <= 0.2 else "SLOWER than"
    print(f"target: 1e4 particles + 2e4 bridges -> 400 x 100: {t:.3f} s per snapshot ({verdict} the 0.2 s target); "
          f"{1e4 / t:,.0f} particles/s; {(1e4 + 3 * 2e4) / t:,.0f} kernel points/s; |int Q - liquid|/liquid = {rel:.1e}")
    tr = time_reading(atoms, bridges)
    print(f"reading the same snapshot from text dumps (atoms + bridges): {tr:.3f} s")
    out.update(dgemm_gflops=gf, target={"atoms": 10_000, "bridges": 20_000, "grid": [400, 100], "cpu_s": t,
                                       "target_cpu_s": 0.2, "liquid_rel_error": rel,
                                       "particles_per_s": 1e4 / t, "kernel_points_per_s": (1e4 + 3 * 2e4) / t},
               reading_cpu_s=tr)
    if args.quick:
        rec.write(args.json)
        return 0
    out["scaling_n"] = []
    out["scaling_grid"] = []
    print("\nscaling with N (bridges = 2 N, grid 400 x 100):")
    print(f"{'N':>8} {'time/s':>8} {'t/t(1e4)':>9} {'particles/s':>12}")
    for n in (2_500, 5_000, 10_000, 20_000, 40_000):
        a, b = scene(n, 2 * n, seed=1)
        tn, _ = time_snapshot(a, b, 400, 100)
        print(f"{n:>8} {tn:8.3f} {tn / t:9.2f} {n / tn:12,.0f}")
        out["scaling_n"].append({"atoms": n, "cpu_s": tn, "over_target": tn / t})
    print("\nscaling with the grid (N = 1e4, 2e4 bridges):")
    print(f"{'grid':>10} {'cells':>8} {'time/s':>8} {'t/t(400x100)':>13}")
    for nx, nz in ((100, 25), (200, 50), (400, 100), (800, 200)):
        tg, _ = time_snapshot(atoms, bridges, nx, nz)
        print(f"{f'{nx}x{nz}':>10} {nx * nz:>8} {tg:8.3f} {tg / t:13.2f}")
        out["scaling_grid"].append({"grid": [nx, nz], "cpu_s": tg, "over_target": tg / t})
    rec.write(args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
