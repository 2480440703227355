# SPDX-License-Identifier: GPL-2.0-or-later
"""Restart (docs/model.md §3.4): 2N steps in one go vs N steps + write_restart + read_restart + N.

A wet stirred periodic assembly; the wet state (films, bridge volumes in the contact
history, bridge shares, event counters) must survive the restart: same liquid state
after 2N steps, and the total liquid unchanged across the restart.
"""
from __future__ import annotations

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

FILM, N = 2e-11, 600

SETTINGS = H.materials() + H.liquid(vmax=4e-11) + """
pair_style gran model hertz tangential history cohesion liquid/migration
pair_coeff * *
timestep 5e-6
fix integr all nve/sphere
"""

OUTPUT = """
compute pl all pair/gran/local id history
dump dl all local {n} pairs{tag}.dump c_pl[1] c_pl[2] c_pl[4]
dump_modify dl format "%.17g %.17g %.17g"
dump da all custom {n} atoms{tag}.dump id x y z f_liquidFilmVolume f_liquidBridgeShare f_liquidBridgeEvents[1] f_liquidBridgeEvents[2]
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
"""


def start(steps_before_restart: bool):
    s = H.header(box=0.008, boundary="p p p") + SETTINGS + f"""
lattice sc 0.00228
create_atoms 1 box
set atom * diameter 0.002 density 2500
run 0
set group all property/atom liquidFilmVolume {FILM}
variable L equal 0.016
variable vx atom 0.5*sin(2*PI*(y+0.37*z)/v_L)
variable vy atom 0.5*sin(2*PI*(z+0.53*x)/v_L+1.7)
variable vz atom 0.5*sin(2*PI*(x+0.71*y)/v_L+2.3)
velocity all set v_vx v_vy v_vz
""" + OUTPUT.format(n=N, tag="") + f"run {N}\n"
    return s + ("write_restart state.restart\n" if steps_before_restart else f"run {N}\n")


def resume():
    return ("atom_modify map array\nnewton off\ncommunicate single vel yes\nread_restart state.restart\n"
            "neighbor 0.0002 bin\nneigh_modify delay 0\n" + SETTINGS + OUTPUT.format(n=N, tag="_b") + f"run {N}\n")


def bridges(rows):
    return {(int(min(a, b)), int(max(a, b))): v for a, b, v in rows if v > 0}


@pytest.mark.parametrize("np_", [1, 2])
def test_restart_keeps_the_wet_state(tmp_path, np_):
    one = H.run(start(False), tmp_path / "one", np_=np_)
    assert one.returncode == 0, one.output[-3000:]
    two = H.run(start(True), tmp_path / "two", np_=np_)
    assert two.returncode == 0, two.output[-3000:]
    res = H.run(resume(), tmp_path / "two", np_=np_)
    assert res.returncode == 0, res.output[-3000:]

    a_end = H.read_dump_custom(tmp_path / "one" / "atoms.dump")[-1]
    b_mid = H.read_dump_custom(tmp_path / "two" / "atoms.dump")[-1]
    b_start, b_end = H.read_dump_custom(tmp_path / "two" / "atoms_b.dump")[::len(H.read_dump_custom(tmp_path / "two" / "atoms_b.dump")) - 1]
    assert a_end[0] == b_end[0] == 2 * N and b_mid[0] == b_start[0] == N
    # the restart restores films, shares and counters exactly
    np.testing.assert_array_equal(b_start[2][:, 4:], b_mid[2][:, 4:])
    pa = dict(H.read_dump_local(tmp_path / "two" / "pairs.dump"))
    pb = dict(H.read_dump_local(tmp_path / "two" / "pairs_b.dump"))
    assert bridges(pa[N]) == bridges(pb[N])          # bridge volumes from the contact history
    assert len(bridges(pa[N])) > 20
    # after N more steps: same liquid state as the uninterrupted run
    total = a_end[2][:, 4].sum() + a_end[2][:, 5].sum()
    assert total == pytest.approx(343 * FILM, rel=1e-12)
    np.testing.assert_allclose(b_end[2][:, 4:6], a_end[2][:, 4:6], rtol=1e-9, atol=1e-9 * FILM)
    np.testing.assert_array_equal(b_end[2][:, 6:], a_end[2][:, 6:])
    pa2 = bridges(dict(H.read_dump_local(tmp_path / "one" / "pairs.dump"))[2 * N])
    pb2 = bridges(pb[2 * N])
    assert pa2.keys() == pb2.keys()
    np.testing.assert_allclose([pb2[k] for k in pa2], [pa2[k] for k in pa2], rtol=1e-9)
