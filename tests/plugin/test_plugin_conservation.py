# SPDX-License-Identifier: GPL-2.0-or-later
"""Liquid conservation in a wet, stirred, fully periodic assembly (docs/model.md §3.4).

343 particles (2 mm, phi ~ 0.3) with 2e-11 m^3 of film each are kicked every 1000 steps
with a deterministic, position-dependent velocity field (so the input is independent of
the number of ranks): thousands of bridge formations and ruptures, across periodic
images and processor boundaries.  Checked on 1, 2 and 4 ranks (4 oversubscribed):
films + bridge shares and films + bridge volumes (each bridge once, from
compute pair/gran/local) are constant to 1e-12 relative, no liquid is lost, and 1 vs 2
ranks give the same totals, bridge counts and event counts.
"""
from __future__ import annotations

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

FILM = 2e-11
KICKS = 8


def script():
    return H.stirred_script(KICKS, FILM)


_CACHE: dict[int, tuple] = {}


def run_stirred(np_, tmp_path_factory):
    """Run the stirred scene once per rank count per session; per dump step totals."""
    if np_ in _CACHE:
        return _CACHE[np_]
    wd = tmp_path_factory.mktemp(f"stirred_np{np_}")
    res = H.run(script(), wd, np_=np_)
    assert res.returncode == 0, res.output[-3000:]
    atoms = H.read_dump_custom(wd / "atoms.dump")
    pairs = dict(H.read_dump_local(wd / "pairs.dump"))
    out = {}
    for step, cols, rows in atoms:
        vb = pairs[step][:, 2] if len(pairs.get(step, [])) else np.zeros(0)
        out[step] = dict(film=rows[:, 1].sum(), share=rows[:, 2].sum(), lost=rows[:, 3].sum(),
                         formed=rows[:, 4].sum(), ruptured=rows[:, 5].sum(),
                         bridges=int((vb > 0).sum()), bridge_volume=vb[vb > 0].sum())
    _CACHE[np_] = (len(atoms[0][2]), out)
    return _CACHE[np_]


@pytest.mark.parametrize("np_", [1, 2, 4])
def test_total_liquid_constant_and_nothing_lost(np_, tmp_path_factory):
    n, out = run_stirred(np_, tmp_path_factory)
    total0 = n * FILM
    steps = sorted(out)
    assert len(steps) >= 2 * KICKS
    for s in steps:
        o = out[s]
        assert o["film"] + o["share"] == pytest.approx(total0, rel=1e-12, abs=0), (np_, s)
        # independent check: films + every bridge once (pair/gran/local rows)
        assert o["film"] + o["bridge_volume"] == pytest.approx(total0, rel=1e-12, abs=0), (np_, s)
        assert o["lost"] == 0.0
    last = out[steps[-1]]
    assert last["formed"] > 1500 and last["ruptured"] > 1500  # many events (counts are exact)
    assert last["bridges"] > 20


@pytest.mark.parametrize("np_", [2, 4])
def test_same_liquid_state_as_on_one_rank(np_, tmp_path_factory):
    """Same bridge counts, event counts and film totals as the serial run.

    The trajectories themselves agree only until round-off in the force sums (their order
    depends on the decomposition) has been amplified by the collisions: up to step 5000
    here, so the liquid state is compared there; the totals are compared throughout.
    """
    n, out = run_stirred(np_, tmp_path_factory)
    _, ref = run_stirred(1, tmp_path_factory)
    assert sorted(out) == sorted(ref)
    for step in sorted(ref):
        o, r = out[step], ref[step]
        assert o["film"] + o["share"] == pytest.approx(r["film"] + r["share"], rel=1e-12), step
        if step > 5000:
            continue
        assert o["bridges"] == r["bridges"], step
        assert o["formed"] == r["formed"] and o["ruptured"] == r["ruptured"], step
        assert o["film"] == pytest.approx(r["film"], rel=1e-9), step
