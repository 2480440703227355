# SPDX-License-Identifier: GPL-2.0-or-later
"""Rupture redistribution to neighbour bridges (docs/model.md §3.3) with 3 and 4 particles.

B sits at the origin touching A (-x), C (+x) and, with four particles, D (+y); all are held
by `fix move linear 0 0 0` while the bridges form, then A is pulled away until the A-B
bridge ruptures.  Half of V_AB goes to A's film (no other wet contact), the other half is
shared by B's remaining wet bridges: V_AB/(2 N_c) each, times chi (the rest to B's film);
a bridge pushed past V_max keeps V_max and the excess goes to B's film.
On 2 ranks B's bridges to C cross the processor boundary (`processors 2 1 1`).
"""
from __future__ import annotations

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

R = 1e-3
OVL = 1e-6                 # initial overlap of touching pairs
VMAX = 8e-11


def script(films, four, chi, np_):
    d = 2 * R - OVL
    xb = -1e-4  # B just left of the rank boundary x = 0 on 2 ranks
    atoms = [(xb - d, 0), (xb, 0), (xb + d, 0)] + ([(xb, d)] if four else [])
    create = "\n".join(f"create_atoms 1 single {x} {y} 0" for x, y in atoms)
    sets = "\n".join(f"set atom {k + 1} property/atom liquidFilmVolume {f}" for k, f in enumerate(films))
    rest = "4" if four else ""
    return (H.header(processors="2 1 1" if np_ == 2 else None) + H.materials() +
            H.liquid(vmax=VMAX, chi=chi) + f"""
pair_style gran model hertz tangential history cohesion liquid/migration
pair_coeff * *
timestep 1e-6
{create}
set atom * diameter {2 * R} density 2500
run 0
{sets}
group ga id 1
group rest id 2 3 {rest}
fix hold rest move linear 0 0 0
fix holda ga move linear 0 0 0
compute pl all pair/gran/local pos id force history
dump dl all local 50 pairs.dump c_pl[7] c_pl[8] c_pl[13]
dump_modify dl format "%.17g %.17g %.17g"
dump da all custom 50 atoms.dump id x y z f_liquidFilmVolume f_liquidBridgeShare f_liquidBridgeEvents[1] f_liquidBridgeEvents[2]
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
run 50
unfix holda
fix pull ga move linear -0.5 0 0
run 1000
""")


def bridges(rows):
    return {(int(min(a, b)), int(max(a, b))): v for a, b, v in rows}


@pytest.mark.parametrize("np_", [1, 2])
@pytest.mark.parametrize("case", ["three", "four", "four_chi", "four_overflow"])
def test_rupture_feeds_neighbour_bridges(tmp_path, case, np_):
    four = case != "three"
    chi = 0.4 if case == "four_chi" else 1.0
    fa, fc, fd = 3e-11, 2e-11, 1e-11
    if case == "four_overflow":
        fc = VMAX - 0.25 * fa / 2  # the A-B half (fa/4 per bridge) overflows B-C by fa/8
    films = [fa, 0.0, fc] + ([fd] if four else [])
    res = H.run(script(films, four, chi, np_), tmp_path, np_=np_)
    assert res.returncode == 0, res.output[-3000:]
    pairs = H.read_dump_local(tmp_path / "pairs.dump")
    atoms = H.read_dump_custom(tmp_path / "atoms.dump")

    # after formation (step 50): every film went into its single bridge (B offers nothing)
    step, b0 = pairs[1][0], bridges(pairs[1][1])
    assert step == 50
    expect0 = {(1, 2): fa, (2, 3): fc, **({(2, 4): fd} if four else {})}
    assert b0.keys() == expect0.keys()
    for k, v in expect0.items():
        assert b0[k] == pytest.approx(v, rel=1e-15)

    # final state: A-B ruptured, B's half shared by its N_c wet bridges
    b1 = bridges(pairs[-1][1])
    assert (1, 2) not in b1 or b1[(1, 2)] == 0.0
    nc = 2 if four else 1
    add = chi * (fa / 2) / nc
    vbc = min(fc + add, VMAX)
    excess = fc + add - vbc
    assert b1[(2, 3)] == pytest.approx(vbc, rel=1e-14)
    if four:
        assert b1[(2, 4)] == pytest.approx(fd + add, rel=1e-14)
    if case == "four_overflow":
        assert excess == pytest.approx(fa / 8, rel=1e-12)
    final = atoms[-1][2]
    film = dict(zip(final[:, 0].astype(int), final[:, 4]))
    assert film[1] == pytest.approx(fa / 2, rel=1e-14)
    assert film[2] == pytest.approx((1 - chi) * fa / 2 + excess, rel=1e-12, abs=1e-14 * fa)
    assert film[3] == 0.0
    # bookkeeping: one formation per bridge and one rupture in total (halves per side)
    events = final[:, 6:8].sum(axis=0)
    assert events[0] == (3 if four else 2) and events[1] == 1
    # conservation of films + bridge shares
    for _, _, rows in atoms:
        assert rows[:, 4].sum() + rows[:, 5].sum() == pytest.approx(sum(films), rel=1e-14)
