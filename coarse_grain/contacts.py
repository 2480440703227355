# SPDX-License-Identifier: GPL-2.0-or-later
"""Wet-contact number per height: liquid bridges per particle in horizontal slabs.

N_c(z) = (wet bridge ends in the slab) / (particle centres in the slab), summed over a set of
snapshots; each pair bridge with V_b > 0 counts once at each of its two particles' heights
(z of the bridge's ends i and j), so N_c is the mean number of liquid bridges a particle at
height z takes part in.  Only atoms of the given types count as particles (wetshear: the free
particles); bridge ends count whatever the type of their particle.  Lengths in the dump's
unit (m for wetshear).
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from coarse_grain.bridges import BridgeColumns, read_bridges
from coarse_grain.dump_reader import Snapshot


def height_bins(H: float) -> np.ndarray:
    """Edges of the slabs over [0, H]: round(H) slabs (at least 4) of equal height, H in the
    length unit the slabs should have (e.g. H / d_p for slabs of about one particle diameter)."""
    return np.linspace(0.0, H, max(4, int(round(H))) + 1)


def snapshot_counts(atoms: Snapshot, bridges: Snapshot, z_edges: np.ndarray, types: Sequence[int],
                    columns: BridgeColumns) -> tuple[np.ndarray, np.ndarray]:
    """(particle centres, wet bridge ends) per slab of one atoms snapshot and its bridges."""
    z_edges = np.asarray(z_edges, float)
    keep = np.isin(atoms.column("type").astype(np.int64), np.asarray(types, dtype=np.int64))
    n_part = np.histogram(atoms.column("z")[keep], bins=z_edges)[0].astype(float)
    br = read_bridges(bridges, columns)
    wet = br.volume > 0
    n_ends = (np.histogram(br.pos_i[wet, 2], bins=z_edges)[0]
              + np.histogram(br.pos_j[wet, 2], bins=z_edges)[0]).astype(float)
    return n_part, n_ends


@dataclass
class ContactProfile:
    """Counts per slab summed over the snapshots ``steps``; ``z_edges`` (nb + 1) in the dump's
    length unit; ``types``: the atom types counted as particles."""

    z_edges: np.ndarray
    n_particles: np.ndarray
    n_wet_ends: np.ndarray
    steps: list[int]
    types: tuple[int, ...]

    @property
    def contact_number(self) -> np.ndarray:
        """N_c per slab (bridges per particle); NaN where a slab holds no particle."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n_particles > 0, self.n_wet_ends / self.n_particles, np.nan)


def contact_profile(pairs: Iterable[tuple[Snapshot, Snapshot]], z_edges: np.ndarray, types: Sequence[int],
                    columns: BridgeColumns) -> ContactProfile:
    """The summed counts of (atoms, bridges) snapshot pairs (same timestep each)."""
    z_edges = np.asarray(z_edges, float)
    n_part, n_ends = np.zeros(z_edges.size - 1), np.zeros(z_edges.size - 1)
    steps = []
    for atoms, bridges in pairs:
        p, e = snapshot_counts(atoms, bridges, z_edges, types, columns)
        n_part += p
        n_ends += e
        steps.append(int(atoms.step))
    return ContactProfile(z_edges=z_edges, n_particles=n_part, n_wet_ends=n_ends, steps=steps,
                          types=tuple(int(t) for t in types))
