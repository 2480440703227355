# SPDX-License-Identifier: GPL-2.0-or-later
"""With no liquid the model must not change the dynamics at all (docs/model.md §3.2: no force
when dry): ~200 particles poured under gravity into a box with primitive walls give
bit-identical positions and velocities with and without `cohesion liquid/migration`
(same neighbour settings: contact_distance_factor set explicitly in both runs)."""
from __future__ import annotations

import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem


def script(cohesion: bool, np_: int):
    coh = " cohesion liquid/migration" if cohesion else ""
    return (H.header(box=0.006, boundary="p p f", processors="2 1 1" if np_ == 2 else None, skin=0.0006) +
            H.materials() + H.liquid() + f"""
neigh_modify contact_distance_factor 1.4
pair_style gran model hertz tangential history{coh}
pair_coeff * *
fix wb all wall/gran model hertz tangential history{coh} primitive type 1 zplane -0.006
timestep 5e-6
lattice sc 0.00215
region fill block -0.006 0.006 -0.006 0.006 -0.005 0.006 units box
create_atoms 1 region fill
set atom * diameter 0.002 density 2500
fix integr all nve/sphere
fix grav all gravity 9.81 vector 0 0 -1
velocity all set 0.01 -0.02 0.0
run 3000
write_dump all custom final.dump id x y z vx vy vz modify format "%d %.17g %.17g %.17g %.17g %.17g %.17g"
""")


@pytest.mark.parametrize("np_", [1, 2])
def test_zero_liquid_is_bit_identical_to_no_cohesion(tmp_path, np_):
    out = {}
    for coh in (False, True):
        wd = tmp_path / ("wet" if coh else "dry")
        res = H.run(script(coh, np_), wd, np_=np_)
        assert res.returncode == 0, res.output[-3000:]
        out[coh] = H.read_dump_custom(wd / "final.dump")[0]
    (_, cols, dry), (_, _, wet) = out[False], out[True]
    assert len(dry) > 100
    assert abs(dry[:, 3].min() - (-0.006 + 0.001)) < 1e-4  # the bottom layer rests on the wall
    assert dry[:, 6].std() > 1e-4  # contacts acted: velocities are not uniform
    assert (wet == dry).all()
