# SPDX-License-Identifier: GPL-2.0-or-later
"""Lost-liquid accounting: a wet pair that leaves the range where LIGGGHTS evaluates it
(s > (cdf-1)(r_i+r_j)) without rupturing is counted in liquidLost, and optionally stops.

Two touching particles form a V_max bridge, then are pulled apart at 50 m/s each with
dt = 1e-6 s: the separation jumps from just below s_c to beyond the evaluation range in
one step, so the bridge is never seen to rupture.
"""
from __future__ import annotations

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

R, VMAX = 1e-3, 8e-11


def script(stop=None, speed=50.0):
    d = 2 * R - 1e-6
    return (H.header(skin=0.0002) + H.materials() + H.liquid(vmax=VMAX) + f"""
pair_style gran model hertz tangential history {H.cohesion(stop_on_lost=stop)}
pair_coeff * *
timestep 1e-6
create_atoms 1 single {-d / 2} 0 0
create_atoms 1 single {d / 2} 0 0
set atom * diameter {2 * R} density 2500
run 0
set atom * property/atom liquidFilmVolume {VMAX / 2}
group g1 id 1
group g2 id 2
fix h1 g1 move linear 0 0 0
fix h2 g2 move linear 0 0 0
run 5
unfix h1
unfix h2
fix p1 g1 move linear -{speed} 0 0
fix p2 g2 move linear {speed} 0 0
dump da all custom 1 atoms.dump id x f_liquidFilmVolume f_liquidBridgeShare f_liquidLost
dump_modify da format "%d %.17g %.17g %.17g %.17g"
run 20
""")


def test_vanished_wet_pair_is_counted_as_lost(tmp_path):
    res = H.run(script(), tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    frames = H.read_dump_custom(tmp_path / "atoms.dump")
    first, last = frames[0][2], frames[-1][2]
    assert first[:, 3].sum() == pytest.approx(VMAX, rel=1e-15)       # the V_max bridge
    np.testing.assert_allclose(last[:, 2], 0.0, atol=1e-30)           # never back to the films
    np.testing.assert_allclose(last[:, 3], 0.0, atol=1e-30)
    np.testing.assert_allclose(last[:, 4], [VMAX / 2, VMAX / 2], rtol=1e-15)
    for _, _, rows in frames:                                        # film + share + lost = total
        assert rows[:, 2:5].sum() == pytest.approx(VMAX, rel=1e-14)


def test_slow_pull_ruptures_and_loses_nothing(tmp_path):
    res = H.run(script(speed=5.0).replace("run 20", "run 200"), tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    last = H.read_dump_custom(tmp_path / "atoms.dump")[-1][2]
    np.testing.assert_allclose(last[:, 2], [VMAX / 2, VMAX / 2], rtol=1e-15)
    assert (last[:, 4] == 0.0).all()


def test_stop_on_lost_liquid(tmp_path):
    res = H.run(script(stop=1), tmp_path)
    assert res.returncode != 0
    assert "lost bridge liquid" in res.output
