# SPDX-License-Identifier: GPL-2.0-or-later
"""Trimming of the pair list (trimDryPairs, liggghts_plugin/dry_pair_compaction.cpp).

The model raises LIGGGHTS' contact_distance_factor so that a stretched bridge of V_max stays
listed up to its rupture distance; at every neighbour-list build it then drops the dry pairs
farther apart than r_i + r_j + skin, which cannot touch before the next build.  Checked on a
wet, stirred, periodic assembly with a rebuild every few tens of steps and thousands of
bridge formations and ruptures, on 1 and 2 ranks:
- trimming changes nothing: positions, velocities, films, shares, lost liquid and event
  counts are identical to the last digit with trimDryPairs on and off;
- it does trim: LIGGGHTS' end-of-run neighbour count (the pair list's size) drops, while
  compute pair/gran/local sees exactly the same bridges.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

FILM = 2e-11


def script(trim: int) -> str:
    return H.stirred_script(4, FILM, trim=trim, extra_atom_cols="x y z vx vy vz")


def run(trim, np_, tmp_path):
    wd = tmp_path / f"trim{trim}_np{np_}"
    res = H.run(script(trim), wd, np_=np_)
    assert res.returncode == 0, res.output[-3000:]
    builds = [int(v) for v in re.findall(r"Neighbor list builds = (\d+)", res.log)]
    listed = [int(v) for v in re.findall(r"Total # of neighbors = (\d+)", res.log)]
    return H.read_dump_custom(wd / "atoms.dump"), dict(H.read_dump_local(wd / "pairs.dump")), builds, listed


@pytest.mark.parametrize("np_", [1, 2])
def test_trimming_changes_nothing_but_the_list(np_, tmp_path):
    atoms_on, pairs_on, builds_on, listed_on = run(1, np_, tmp_path)
    atoms_off, pairs_off, builds_off, listed_off = run(0, np_, tmp_path)
    assert builds_on == builds_off and sum(builds_on) > 50  # many builds, the same ones

    assert [s for s, _, _ in atoms_on] == [s for s, _, _ in atoms_off]
    for (step, cols, on), (_, _, off) in zip(atoms_on, atoms_off):
        assert np.array_equal(on, off), f"step {step}: state differs with trimDryPairs on vs off"
    last = atoms_on[-1][2]
    assert last[:, cols.index("f_liquidBridgeEvents[2]")].sum() > 500  # ruptures happened
    assert last[:, cols.index("f_liquidLost")].sum() == 0.0

    assert len(listed_on) == len(listed_off) == 5  # run 0 + 4 kicks
    assert sum(listed_on) < 0.7 * sum(listed_off), (listed_on, listed_off)
    assert sorted(pairs_on) == sorted(pairs_off)
    for step in pairs_off:
        on, off = pairs_on[step], pairs_off[step]
        wet_on = np.sort(on[on[:, 2] > 0, 2]) if len(on) else np.zeros(0)
        wet_off = np.sort(off[off[:, 2] > 0, 2]) if len(off) else np.zeros(0)
        assert np.array_equal(wet_on, wet_off), f"step {step}: bridges differ"
