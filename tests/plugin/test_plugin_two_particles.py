# SPDX-License-Identifier: GPL-2.0-or-later
"""Two particles brought together and pulled apart (docs/model.md §3.1-§3.3), real LIGGGHTS.

Positions are prescribed with `fix move linear`, so the pair separation is known at every
step; the pair force and the bridge volume come from `compute pair/gran/local` each step.
On 2 ranks (`processors 2 1 1`) each particle lives on a different rank (owned/ghost pair).
"""
from __future__ import annotations

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

R = 1e-3            # particle radius, m
V = 0.25            # speed of each particle, m/s
DT = 1e-6
GAMMA, THETA_DEG = 0.072, 20.0
THETA = np.deg2rad(THETA_DEG)
N_IN, N_OUT = 100, 900   # steps approaching (40 to contact), steps withdrawing


def script(film1, film2, vmax, np_):
    g0 = 1e-5  # initial gap of each particle to x = 0 (gap 2e-5 between them)
    return (H.header(processors="2 1 1" if np_ == 2 else None) + H.materials() +
            H.liquid(gamma=GAMMA, theta=THETA_DEG, vmax=vmax) + f"""
pair_style gran model hertz tangential history cohesion liquid/migration
pair_coeff * *
timestep {DT}
create_atoms 1 single -{R + g0} 0 0
create_atoms 1 single {R + g0} 0 0
set atom * diameter {2 * R} density 2500
run 0
set atom 1 property/atom liquidFilmVolume {film1}
set atom 2 property/atom liquidFilmVolume {film2}
group g1 id 1
group g2 id 2
compute pl all pair/gran/local pos id force history
compute tot all reduce sum f_liquidFilmVolume f_liquidBridgeShare
thermo_style custom step c_tot[1] c_tot[2]
thermo 100
dump dl all local 1 pairs.dump c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] c_pl[6] c_pl[7] c_pl[8] c_pl[9] c_pl[10] c_pl[11] c_pl[12] c_pl[13]
dump_modify dl format "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
dump da all custom 1 atoms.dump id x y z f_liquidFilmVolume f_liquidBridgeShare
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g"
""" + H.approach_and_retreat(V, N_IN, N_OUT))


def run_pair(tmp_path, film1, film2, vmax, np_):
    res = H.run(script(film1, film2, vmax, np_), tmp_path, np_=np_)
    assert res.returncode == 0, res.output[-3000:]
    pairs = {step: rows for step, rows in H.read_dump_local(tmp_path / "pairs.dump")}
    atoms = {step: rows for step, _, rows in H.read_dump_custom(tmp_path / "atoms.dump")}
    return res, pairs, atoms


def separation(atoms_rows):
    x1, x2 = atoms_rows[0, 1:4], atoms_rows[1, 1:4]
    return np.linalg.norm(x2 - x1) - 2 * R


@pytest.mark.parametrize("np_", [1, 2])
def test_formation_all_liquid_force_rupture_and_return(tmp_path, np_):
    f1, f2, vmax = 1e-11, 2e-11, 8e-11
    res, pairs, atoms = run_pair(tmp_path, f1, f2, vmax, np_)
    steps = sorted(atoms)
    wet_steps = [s for s in steps if s in pairs and len(pairs[s]) and pairs[s][0, 12] > 0]
    assert wet_steps, "no bridge formed"
    # 3.1, available <= V_max: the bridge takes both films
    first = wet_steps[0]
    vb = pairs[first][0, 12]
    assert vb == pytest.approx(f1 + f2, rel=1e-14)
    assert np.all(np.abs(atoms[first][:, 4]) < 1e-14 * vb)
    # the bridge forms on contact only (overlap >= 0 the step it is decided)
    assert separation(atoms[first - 1]) <= 0.0
    assert all(separation(atoms[s]) > 0 for s in steps if s < first - 1)
    # 3.2: force vs separation equals Willett's formula while separated after touching
    checked = 0
    for s in wet_steps:
        row = pairs[s][0]
        xi, xj, fi = row[0:3], row[3:6], row[9:12]
        d = xi - xj
        r = np.linalg.norm(d)
        sep = r - 2 * R
        if sep <= 0:
            continue
        assert row[12] == vb  # bridge volume unchanged by stretching
        f_expect = -H.willett(sep, vb, R, GAMMA, THETA) * d / r  # r_eff = 2 R1 R2/(R1+R2) = R
        np.testing.assert_allclose(fi, f_expect, rtol=1e-10, atol=1e-10 * np.abs(f_expect).max())
        checked += 1
    assert checked > 100
    # rupture exactly at s_c: the last wet step is within s_c, the next one beyond it
    last = wet_steps[-1]
    sc = H.rupture_distance(vb, THETA)
    assert separation(atoms[last]) <= sc < separation(atoms[last + 1])
    assert (last + 1) not in pairs or len(pairs[last + 1]) == 0
    # 3.3: no other wet contact on either side: each half back to its film
    np.testing.assert_allclose(atoms[steps[-1]][:, 4], [vb / 2, vb / 2], rtol=1e-14)
    np.testing.assert_allclose(atoms[steps[-1]][:, 5], [0, 0], atol=1e-25)
    # total liquid (films + bridge shares) constant at every step; shares = the whole bridge
    total = np.array([atoms[s][:, 4].sum() + atoms[s][:, 5].sum() for s in steps])
    np.testing.assert_allclose(total, f1 + f2, rtol=1e-14)
    np.testing.assert_allclose(atoms[wet_steps[-1]][:, 5], [vb / 2, vb / 2], rtol=1e-15)


@pytest.mark.parametrize("np_", [1, 2])
def test_formation_capped_at_vmax_with_proportional_shares(tmp_path, np_):
    f1, f2, vmax = 6e-11, 3e-11, 4e-11
    res, pairs, atoms = run_pair(tmp_path, f1, f2, vmax, np_)
    wet_steps = [s for s in sorted(pairs) if len(pairs[s]) and pairs[s][0, 12] > 0]
    first = wet_steps[0]
    assert pairs[first][0, 12] == pytest.approx(vmax, rel=1e-15)
    # each film gives a share proportional to its own volume: V_f (1 - V_max/(V_f1+V_f2))
    keep = 1 - vmax / (f1 + f2)
    np.testing.assert_allclose(atoms[first][:, 4], [f1 * keep, f2 * keep], rtol=1e-13)
    # after the rupture each film gets V_max/2 back
    final = atoms[max(atoms)]
    np.testing.assert_allclose(final[:, 4], [f1 * keep + vmax / 2, f2 * keep + vmax / 2], rtol=1e-13)
    np.testing.assert_allclose(final[:, 4].sum(), f1 + f2, rtol=1e-14)


def dry_reference_script() -> str:
    """The same approach and retreat without the liquid model (pair_style gran hertz alone): the
    force of the contact law only."""
    text = script(0.0, 0.0, 8e-11, 1).replace(" cohesion liquid/migration", "")
    drop = ("set atom 1 property/atom", "set atom 2 property/atom", "compute tot ", "thermo_style ")
    lines = [ln for ln in text.splitlines() if not ln.startswith(drop)]
    lines = [ln.replace(" f_liquidFilmVolume f_liquidBridgeShare", "").replace(' "%d %.17g %.17g %.17g %.17g %.17g"',
                                                                                ' "%d %.17g %.17g %.17g"')
             for ln in lines]
    return "\n".join(lines) + "\n"


def test_dry_particles_feel_no_capillary_force(tmp_path):
    """No liquid: no bridge ever (V_b = 0), no force while separated, films and shares stay zero,
    and while touching the pair force is the contact law's alone: equal, step by step, to the
    force of the same motion without the liquid model."""
    res, pairs, atoms = run_pair(tmp_path / "wet_model", 0.0, 0.0, 8e-11, 1)
    ref = H.run(dry_reference_script(), tmp_path / "no_model")
    assert ref.returncode == 0, ref.output[-3000:]
    ref_pairs = {step: rows for step, rows in H.read_dump_local(tmp_path / "no_model" / "pairs.dump")}
    touching = 0
    for s in sorted(atoms):
        np.testing.assert_array_equal(atoms[s][:, 4:6], 0.0)      # film and bridge share
        rows, want = pairs.get(s, np.zeros((0, 0))), ref_pairs.get(s, np.zeros((0, 0)))
        assert len(rows) == len(want), s
        if not len(rows):
            continue
        assert rows[0, 12] == 0.0
        assert separation(atoms[s]) <= 0.0                        # rows only while touching
        np.testing.assert_allclose(rows[0, 9:12], want[0, 9:12], rtol=1e-12, atol=1e-15)
        touching += 1
    assert touching > 10           # the contact was reached and its force compared


EXTRA = {
    "hooke": "fix cv all property/global characteristicVelocity scalar 0.5",
    "hooke/stiffness": "fix k1 all property/global kn peratomtypepair 1 1000\n"
                       "fix k2 all property/global kt peratomtypepair 1 1000\n"
                       "fix k3 all property/global gamman peratomtypepair 1 1\n"
                       "fix k4 all property/global gammat peratomtypepair 1 1",
    "hertz/stiffness": "fix k1 all property/global kn peratomtypepair 1 1e5\n"
                       "fix k2 all property/global kt peratomtypepair 1 1e5\n"
                       "fix k3 all property/global gamman peratomtypepair 1 1\n"
                       "fix k4 all property/global gammat peratomtypepair 1 1",
    "hertz rolling_friction cdt": "fix rf all property/global coefficientRollingFriction peratomtypepair 1 0.1",
    "hertz rolling_friction epsd2": "fix rf all property/global coefficientRollingFriction peratomtypepair 1 0.1",
}


@pytest.mark.parametrize("model", sorted(EXTRA))
def test_other_normal_models_form_and_rupture(tmp_path, model):
    """Every registered combination loads; V_b is the first history column for each."""
    normal, _, rolling = model.partition(" ")
    text = script(1e-11, 2e-11, 8e-11, 1).replace("model hertz", f"model {normal}")
    text = text.replace("cohesion liquid/migration", f"cohesion liquid/migration {rolling}")
    text = text.replace("pair_style gran", EXTRA[model] + "\npair_style gran", 1)
    res = H.run(text, tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    pairs = dict(H.read_dump_local(tmp_path / "pairs.dump"))
    atoms = {step: rows for step, _, rows in H.read_dump_custom(tmp_path / "atoms.dump")}
    vbs = [rows[0, 12] for rows in pairs.values() if len(rows)]
    assert max(vbs) == pytest.approx(3e-11, rel=1e-14)
    np.testing.assert_allclose(atoms[max(atoms)][:, 4], [1.5e-11, 1.5e-11], rtol=1e-14)
