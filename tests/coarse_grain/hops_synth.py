# SPDX-License-Identifier: GPL-2.0-or-later
"""A synthetic random walk of tagged liquid parcels on a lattice, written as LIGGGHTS dumps.

Particles sit still on a cubic lattice (spacing d_p, periodic in y); each lattice bond is a
contact or not.  Every step: (1) each non-contact bond becomes a contact with probability
p_form and takes both particles' films (docs/model.md §3.1); (2) each contact of the start of the
step breaks with probability p_rupture; a wet one ruptures by the rule of docs/model.md §3.3 (half
per side, shared equally by that side's contacts after the step, or to its film).  Tagged
parcels of liquid follow the same events (a parcel in a ruptured bridge picks a side with
probability 1/2 and a receiver uniformly), so their mean squared x displacement per unit
strain is the walk's diffusivity, measured independently of the hop statistics.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

D_P = 1e-3          # m
DT_STEP = 1e-5      # s per timestep
STEPS_PER_DUMP = 1000


def _bonds(nx, ny, nz):
    idx = np.arange(nx * ny * nz).reshape(nx, ny, nz)
    pairs = [np.stack([idx[:-1].ravel(), idx[1:].ravel()], 1),                      # x bonds
             np.stack([idx.ravel(), np.roll(idx, -1, axis=1).ravel()], 1),            # y bonds (periodic)
             np.stack([idx[:, :, :-1].ravel(), idx[:, :, 1:].ravel()], 1)]            # z bonds
    return np.concatenate(pairs)


def simulate(out: Path, *, nx=20, ny=5, nz=4, steps=80, p_rupture=0.1, p_form=0.9, n_parcels=20000,
             seed=0, band=3.25, start_margin=3.0):
    """Write out/atoms.N.txt, out/bridges.N.txt (one dump per step, strain 0.02 apart); returns
    the parcels' truth: "D_step" = <(x_{k+1} - x_k)^2> / (2 x 0.02) over the parcels in the band
    |x_k| < band, the diffusivity per unit strain of one interval's increments (the hop
    diffusivity), "D_long" = half the slope of
    their MSD against strain (differs from D_step by the correlation of successive hops on the
    lattice, a few %), "msd", "gdot" (1/s)."""
    rng = np.random.default_rng(seed)
    out.mkdir(parents=True, exist_ok=True)
    # parcels start at |x| < band + start_margin: the band holds parcels that came in from outside too
    n = nx * ny * nz
    I, J, K = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    pos = np.stack([I.ravel() - (nx - 1) / 2, J.ravel() + 0.5, K.ravel() + 1.0], 1)      # in d_p
    B = _bonds(nx, ny, nz)
    nb = B.shape[0]
    contact = rng.random(nb) < p_form / (p_form + p_rupture)
    vol = np.where(contact, 1.0, 0.0)
    film = np.zeros(n)
    mid = 0.5 * (pos[B[:, 0]] + pos[B[:, 1]])
    ywrap = np.abs(pos[B[:, 1], 1] - pos[B[:, 0], 1]) > 1.5                             # across y = 0
    mid[ywrap, 1] = (pos[B[:, 0], 1][ywrap] + (pos[B[:, 1], 1][ywrap] + ny)) / 2 % ny
    # parcels: distributed like the liquid, in the middle third of the cell (away from the x ends)
    central = contact & (np.abs(mid[:, 0]) < band + start_margin)
    p_bond = rng.choice(np.flatnonzero(central), size=n_parcels, p=vol[central] / vol[central].sum())
    p_part = np.full(n_parcels, -1)           # >= 0: the parcel is in this particle's film
    x0 = mid[p_bond, 0].copy()
    gdot = 1.0 / (STEPS_PER_DUMP * DT_STEP) * 0.02           # strain 0.02 per dump interval
    msd, inc2 = [0.0], []
    x_prev = x0.copy()
    # incident bonds of each particle, padded with -1: (n, 6)
    inc = np.full((n, 6), -1)
    fill = np.zeros(n, int)
    for b, (i, j) in enumerate(B):
        for p in (i, j):
            inc[p, fill[p]] = b
            fill[p] += 1

    def receivers(p):
        """(len(p), 6) mask of p's bonds that are contacts, and their count."""
        valid = (inc[p] >= 0) & contact[np.maximum(inc[p], 0)]
        return valid, valid.sum(axis=1)

    def parcel_x():
        return np.where(p_part >= 0, pos[np.maximum(p_part, 0), 0], mid[np.maximum(p_bond, 0), 0])

    _write(out, 0, pos, vol, contact, film, B, nx, ny, nz)
    for step in range(1, steps + 1):
        start = contact.copy()
        # (1) formation: takes both films (sequentially where a film is there to take: rare)
        formed = np.flatnonzero(~start & (rng.random(nb) < p_form))
        contact[formed] = True
        vol[formed] = 0.0
        for b in rng.permutation(formed[(film[B[formed, 0]] > 0) | (film[B[formed, 1]] > 0)]):
            i, j = B[b]
            vol[b] = film[i] + film[j]
            film[i] = film[j] = 0.0
            moved = (p_part == i) | (p_part == j)
            p_bond[moved], p_part[moved] = b, -1
        # (2) rupture of the contacts of the start of the step, liquid to the contacts after it
        broken = np.flatnonzero(start & (rng.random(nb) < p_rupture))
        contact[broken] = False
        wetb = broken[vol[broken] > 0]
        gain = np.zeros(nb)
        for s in (0, 1):
            p = B[wetb, s]
            valid, cnt = receivers(p)
            share = np.where(cnt > 0, 0.5 * vol[wetb] / np.maximum(cnt, 1), 0.0)
            np.add.at(gain, inc[p][valid], np.repeat(share, cnt))
            np.add.at(film, p[cnt == 0], 0.5 * vol[wetb][cnt == 0])
        # parcels in the ruptured bridges: a side, then a receiver uniformly (or the film)
        hit = np.flatnonzero((p_part < 0) & np.isin(p_bond, wetb))
        p = B[p_bond[hit], rng.integers(0, 2, hit.size)]
        valid, cnt = receivers(p)
        k = np.floor(rng.random(hit.size) * cnt).astype(int)
        pick = np.argmax(np.cumsum(valid, axis=1) > k[:, None], axis=1)
        to_film = cnt == 0
        p_bond[hit[~to_film]] = inc[p[~to_film], pick[~to_film]]
        p_part[hit[to_film]] = p[to_film]
        vol[wetb] = 0.0
        vol += gain
        vol[~contact] = 0.0
        xk = parcel_x()
        inb = np.abs(x_prev) < band                  # parcels in the band at the start of the step
        inc2.append(float(np.mean((xk[inb] - x_prev[inb]) ** 2)))
        x_prev = xk
        msd.append(float(np.mean((xk - x0) ** 2)))
        _write(out, step, pos, vol, contact, film, B, nx, ny, nz)
    msd = np.asarray(msd)
    strain = 0.02 * np.arange(msd.size)
    return {"msd": msd, "strain_per_step": 0.02, "gdot": gdot,
            "D_step": float(np.mean(inc2) / (2 * 0.02)),                      # one-interval increments
            "D_long": float(np.polyfit(strain, msd, 1)[0] / 2)}              # long-time MSD slope


def _write(out, k, pos, vol, contact, film, B, nx, ny, nz):
    step = k * STEPS_PER_DUMP
    box = (f"ITEM: BOX BOUNDS ff pp ff\n{-nx / 2 * D_P} {nx / 2 * D_P}\n0 {ny * D_P}\n0 {(nz + 2) * D_P}\n")
    n = pos.shape[0]
    share = np.zeros(n)
    np.add.at(share, B[contact, 0], 0.5 * vol[contact])
    np.add.at(share, B[contact, 1], 0.5 * vol[contact])
    ids = np.arange(1, n + 1)
    rows = np.column_stack([ids, np.ones(n), pos * D_P, np.zeros((n, 3)), np.full(n, 0.5 * D_P), np.ones(n),
                            film * 1e-12, share * 1e-12])
    with open(out / f"atoms.{step}.txt", "w") as f:
        f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n{box}"
                "ITEM: ATOMS id type x y z vx vy vz radius mass f_liquidFilmVolume f_liquidBridgeShare\n")
        np.savetxt(f, rows, fmt="%.10g")
    c = np.flatnonzero(contact)
    rows = np.column_stack([pos[B[c, 0]] * D_P, pos[B[c, 1]] * D_P, ids[B[c, 0]], ids[B[c, 1]], np.zeros(c.size),
                            vol[c] * 1e-12])
    with open(out / f"bridges.{step}.txt", "w") as f:
        f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{c.size}\n{box}"
                "ITEM: ENTRIES c_b[1] c_b[2] c_b[3] c_b[4] c_b[5] c_b[6] c_b[7] c_b[8] c_b[9] c_b[10]\n")
        np.savetxt(f, rows, fmt="%.10g")
