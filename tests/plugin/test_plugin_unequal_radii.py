# SPDX-License-Identifier: GPL-2.0-or-later
"""Unequal radii (polydisperse particles), real LIGGGHTS with the liquid/migration plugin.

docs/model.md §3.2: the force uses the pair's effective radius r = 2 R1 R2/(R1 + R2) (in F0 and in
s^ = s sqrt(r/V_b)), the separation is s = |x1 - x2| - (R1 + R2), and the rupture distance
s_c = (1 + theta/2) V_b^(1/3) does not depend on the radii.  docs/model.md §3.1 and §3.3: the
exchange does not depend on them either: at formation each film gives its offer (all of it,
or a share proportional to its volume beyond V_max), at rupture each side gets V_b/2.  This is
also what MercuryDPM's LiquidMigrationWilletInteraction does (2 getEffectiveRadius(), the same
rupture distance, pFraction = V_f^P/(V_f^P + V_f^I), 0.5 V_b per side).

- two spheres with radii 1 mm and 0.5 mm (`fix move linear`, known separation): Willett's
  force at every separated step, rupture between the two steps that bracket s_c, the films
  after formation and rupture, on 1 and 2 ranks and with either particle listed first; the
  registered cut-off uses the smaller radius (a conservative bound) and a V_max bridge
  between two particles of that smallest radius still ruptures inside LIGGGHTS' range;
- a big particle between two small ones: its film is split over its two new bridges, the
  ruptured bridge feeds the remaining one, the last rupture returns V_b/2 to each side;
- a polydisperse bed (diameters 1.2-2.4 mm), stirred and compressed for 8000 steps, on 1 and
  2 ranks: total liquid constant to 1e-12 relative, nothing lost; trimming of the pair list
  (per-pair r_i + r_j + skin) changes nothing.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

R_BIG, R_SMALL = 1e-3, 0.5e-3                    # radius ratio 2
REFF = 2 * R_BIG * R_SMALL / (R_BIG + R_SMALL)    # docs/model.md §3.2: 2/3 mm
V = 0.25            # speed of each particle, m/s (separation changes 0.5 um per step)
DT = 1e-6
GAMMA, THETA_DEG = 0.072, 20.0
THETA = np.deg2rad(THETA_DEG)
N_IN, N_OUT = 100, 1200   # steps approaching (contact at step 40), steps withdrawing


def pair_script(radii, films, vmax, np_, far_big=False):
    """Two particles of radii `radii` (the first at -x) approach, touch and separate.  With
    far_big, a dry third particle of radius R_BIG sits far away (created first, id 1)."""
    g0 = 1e-5  # initial gap of each particle to x = 0
    (r1, r2), (f1, f2) = radii, films
    far = "create_atoms 1 single 0 0.006 0\n" if far_big else ""
    first = 2 if far_big else 1
    sets = f"set atom {first} diameter {2 * r1} density 2500\nset atom {first + 1} diameter {2 * r2} density 2500\n"
    if far_big:
        sets = f"set atom 1 diameter {2 * R_BIG} density 2500\n" + sets
    return (H.header(processors="2 1 1" if np_ == 2 else None) + H.materials() +
            H.liquid(gamma=GAMMA, theta=THETA_DEG, vmax=vmax) + f"""
pair_style gran model hertz tangential history {H.cohesion(stop_on_lost=1)}
pair_coeff * *
timestep {DT}
{far}create_atoms 1 single -{r1 + g0} 0 0
create_atoms 1 single {r2 + g0} 0 0
{sets}run 0
set atom {first} property/atom liquidFilmVolume {f1}
set atom {first + 1} property/atom liquidFilmVolume {f2}
group g1 id {first}
group g2 id {first + 1}
compute pl all pair/gran/local pos id force history
compute tot all reduce sum f_liquidFilmVolume f_liquidBridgeShare f_liquidLost
thermo_style custom step c_tot[1] c_tot[2] c_tot[3]
thermo 100
dump dl all local 1 pairs.dump c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] c_pl[6] c_pl[7] c_pl[8] c_pl[9] c_pl[10] c_pl[11] c_pl[12] c_pl[13]
dump_modify dl format "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
dump da g1 custom 1 atoms1.dump id x y z radius f_liquidFilmVolume f_liquidBridgeShare
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g %.17g"
dump db g2 custom 1 atoms2.dump id x y z radius f_liquidFilmVolume f_liquidBridgeShare
dump_modify db format "%d %.17g %.17g %.17g %.17g %.17g %.17g"
""" + H.approach_and_retreat(V, N_IN, N_OUT))


def run_pair(tmp_path, radii, films, vmax, np_, far_big=False):
    res = H.run(pair_script(radii, films, vmax, np_, far_big), tmp_path, np_=np_)
    assert res.returncode == 0, res.output[-3000:]
    pairs = {step: rows for step, rows in H.read_dump_local(tmp_path / "pairs.dump")}
    a1 = {step: rows[0] for step, _, rows in H.read_dump_custom(tmp_path / "atoms1.dump")}
    a2 = {step: rows[0] for step, _, rows in H.read_dump_custom(tmp_path / "atoms2.dump")}
    assert sorted(a1) == sorted(a2)
    # the radii LIGGGHTS really used (dump column radius)
    assert a1[0][4] == radii[0] and a2[0][4] == radii[1]
    return res, pairs, a1, a2


def separation(p1, p2, radii):
    """Surface gap of the pair, s = |x1 - x2| - (R1 + R2) (docs/model.md §3.2)."""
    return np.linalg.norm(p2[1:4] - p1[1:4]) - (radii[0] + radii[1])


def wet_rows(pairs):
    """step -> the pair's row, for the steps on which the pair holds a bridge (V_b = column 13)."""
    return {s: rows[0] for s, rows in sorted(pairs.items()) if len(rows) and rows[0, 12] > 0}


def logged_cutoff(log):
    """(r_min, contact_distance_factor) printed by the model at the last init (pair instance)."""
    m = re.findall(r"liquid/migration \(pair\): s_c\(V_max\) = \S+ m, r_min = (\S+) m -> "
                   r"contact_distance_factor >= (\S+)", log)
    assert m, "no cut-off line in the log"
    return float(m[-1][0]), float(m[-1][1])


@pytest.mark.parametrize("np_", [1, 2])
@pytest.mark.parametrize("big_first", [True, False], ids=["big-small", "small-big"])
def test_willett_force_and_rupture_for_unequal_radii(tmp_path, np_, big_first):
    radii = (R_BIG, R_SMALL) if big_first else (R_SMALL, R_BIG)
    f1, f2, vmax = 1e-11, 2e-11, 8e-11
    res, pairs, a1, a2 = run_pair(tmp_path, radii, (f1, f2), vmax, np_)
    steps = sorted(a1)
    wet = wet_rows(pairs)
    assert wet, "no bridge formed"
    first = min(wet)
    vb = wet[first][12]
    # 3.1, available <= V_max: the bridge takes both films, whatever the radii
    assert vb == pytest.approx(f1 + f2, rel=1e-14)
    assert abs(a1[first][5]) < 1e-14 * vb and abs(a2[first][5]) < 1e-14 * vb
    # formation on contact: touching the step it was decided, apart before
    assert separation(a1[first - 1], a2[first - 1], radii) <= 0.0
    assert all(separation(a1[s], a2[s], radii) > 0 for s in steps if s < first - 1)

    # 3.2: the force at every separated wet step is Willett's with r = 2 R1 R2/(R1+R2)
    seps, measured, alt = [], [], {r: [] for r in (R_BIG, R_SMALL, 0.5 * (R_BIG + R_SMALL))}
    for s, row in wet.items():
        xi, xj, fi = row[0:3], row[3:6], row[9:12]
        d = xi - xj
        r = np.linalg.norm(d)
        sep = r - (R_BIG + R_SMALL)
        if sep <= 0:
            continue
        assert row[12] == vb  # stretching leaves V_b unchanged
        f_expect = -H.willett(sep, vb, REFF, GAMMA, THETA) * d / r
        np.testing.assert_allclose(fi, f_expect, rtol=1e-10, atol=1e-10 * np.abs(f_expect).max())
        seps.append(sep)
        measured.append(np.linalg.norm(fi))
        for ra in alt:
            alt[ra].append(H.willett(sep, vb, ra, GAMMA, THETA))
    seps, measured = np.array(seps), np.array(measured)
    assert len(seps) > 500 and seps.min() < 0.02 * seps.max()  # from contact to near s_c
    # the check discriminates: a radius of one particle or their mean is off by > 10 %
    for ra, f_alt in alt.items():
        assert np.max(np.abs(np.array(f_alt) / measured - 1)) > 0.1, ra

    # rupture at s_c = (1 + theta/2) V_b^(1/3), between the two steps that bracket it
    last = max(wet)
    sc = H.rupture_distance(vb, THETA)
    assert separation(a1[last], a2[last], radii) <= sc < separation(a1[last + 1], a2[last + 1], radii)
    assert (last + 1) not in pairs or len(pairs[last + 1]) == 0
    assert last < steps[-1] - 10

    # 3.3: no other wet contact: V_b/2 back to each film (not split by radius)
    end = steps[-1]
    np.testing.assert_allclose([a1[end][5], a2[end][5]], [vb / 2, vb / 2], rtol=1e-14)
    assert a1[end][6] == 0.0 and a2[end][6] == 0.0
    total = np.array([a1[s][5] + a1[s][6] + a2[s][5] + a2[s][6] for s in steps])
    np.testing.assert_allclose(total, f1 + f2, rtol=1e-14)

    # cut-off (docs/plugin.md "Cut-off"): registered for the smallest radius, which bounds
    # every pair's range (cdf - 1)(R1 + R2) >= 1.1 s_c(V_max) from below
    rmin, cdf = logged_cutoff(res.log)
    assert rmin == pytest.approx(R_SMALL, rel=1e-5)
    sc_max = H.rupture_distance(vmax, THETA)
    assert cdf == pytest.approx(1 + 1.1 * sc_max / (2 * R_SMALL), rel=1e-5)


@pytest.mark.parametrize("np_", [1, 2])
@pytest.mark.parametrize("films", [(6e-11, 3e-11), (3e-11, 6e-11)], ids=["big-wetter", "small-wetter"])
def test_capped_formation_and_rupture_shares_for_unequal_radii(tmp_path, np_, films):
    """V_max < V_f1 + V_f2: each film gives V_max V_f/(V_f1 + V_f2) (3.1), each side gets
    V_max/2 back at rupture (3.3), with the big particle the wetter or the drier one."""
    f1, f2 = films
    vmax = 4e-11
    radii = (R_BIG, R_SMALL)
    res, pairs, a1, a2 = run_pair(tmp_path, radii, films, vmax, np_)
    steps = sorted(a1)
    wet = wet_rows(pairs)
    first, last = min(wet), max(wet)
    assert wet[first][12] == pytest.approx(vmax, rel=1e-15)
    keep = 1 - vmax / (f1 + f2)
    np.testing.assert_allclose([a1[first][5], a2[first][5]], [f1 * keep, f2 * keep], rtol=1e-13)
    np.testing.assert_allclose([a1[first][6], a2[first][6]], [vmax / 2, vmax / 2], rtol=1e-15)
    sc = H.rupture_distance(vmax, THETA)
    assert separation(a1[last], a2[last], radii) <= sc < separation(a1[last + 1], a2[last + 1], radii)
    end = steps[-1]
    np.testing.assert_allclose([a1[end][5], a2[end][5]], [f1 * keep + vmax / 2, f2 * keep + vmax / 2],
                               rtol=1e-13)
    total = np.array([a1[s][5] + a1[s][6] + a2[s][5] + a2[s][6] for s in steps])
    np.testing.assert_allclose(total, f1 + f2, rtol=1e-14)


def test_vmax_bridge_between_smallest_particles_ruptures_in_range(tmp_path):
    """The tightest pair for the cut-off: two particles of the smallest radius with a V_max
    bridge, next to a big particle created first (so its radius is the first one LIGGGHTS
    sees).  With stopOnLostLiquid on the run would stop if the pair left the evaluated range
    (cdf - 1) 2 r_min before its rupture at s_c(V_max)."""
    vmax = 8e-11
    radii = (R_SMALL, R_SMALL)
    res, pairs, a1, a2 = run_pair(tmp_path, radii, (5e-11, 5e-11), vmax, 1, far_big=True)
    rmin, cdf = logged_cutoff(res.log)
    assert rmin == pytest.approx(R_SMALL, rel=1e-5)
    wet = wet_rows(pairs)
    assert wet[min(wet)][12] == pytest.approx(vmax, rel=1e-15)
    last = max(wet)
    sc = H.rupture_distance(vmax, THETA)
    assert separation(a1[last], a2[last], radii) <= sc < separation(a1[last + 1], a2[last + 1], radii)
    # evaluated up to rupture: the range exceeds s_c(V_max), by the 10 % margin only
    assert sc < (cdf - 1) * 2 * R_SMALL < 1.2 * sc
    lost = res.thermo()["tot[3]"]  # thermo prints c_tot[3] as tot[3]
    assert len(lost) > 10
    assert np.all(lost == 0.0)
    end = max(a1)
    # capped formation kept 5e-11 (1 - V_max/1e-10) in each film, rupture gave V_max/2 back
    np.testing.assert_allclose([a1[end][5], a2[end][5]], [5e-11, 5e-11], rtol=1e-13)


# --- a big particle between two small ones (3.1 with n_p = 2, 3.3 with N_c = 1) ---------------

OVL = 1e-6  # initial overlap of the touching pairs


def three_script(films, np_):
    xb = -1e-4  # the big particle B just left of the rank boundary x = 0 on 2 ranks
    xa = xb - (R_BIG + R_SMALL - OVL)
    xc = xb + (R_BIG + R_SMALL - OVL)
    sets = "\n".join(f"set atom {k + 1} property/atom liquidFilmVolume {f}" for k, f in enumerate(films))
    return (H.header(processors="2 1 1" if np_ == 2 else None) + H.materials() +
            H.liquid(vmax=8e-11) + f"""
pair_style gran model hertz tangential history {H.cohesion(stop_on_lost=1)}
pair_coeff * *
timestep 1e-6
create_atoms 1 single {xa} 0 0
create_atoms 1 single {xb} 0 0
create_atoms 1 single {xc} 0 0
set atom 1 diameter {2 * R_SMALL} density 2500
set atom 2 diameter {2 * R_BIG} density 2500
set atom 3 diameter {2 * R_SMALL} density 2500
run 0
{sets}
group ga id 1
group gb id 2
group gc id 3
fix holda ga move linear 0 0 0
fix holdb gb move linear 0 0 0
fix holdc gc move linear 0 0 0
compute pl all pair/gran/local id history
dump dl all local 50 pairs.dump c_pl[1] c_pl[2] c_pl[4]
dump_modify dl format "%.17g %.17g %.17g"
dump da all custom 50 atoms.dump id radius f_liquidFilmVolume f_liquidBridgeShare f_liquidBridgeEvents[1] f_liquidBridgeEvents[2]
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g"
run 50
unfix holda
fix pulla ga move linear -0.5 0 0
run 800
unfix holdc
fix pullc gc move linear 0.5 0 0
run 1000
""")


def bridges(rows):
    return {(int(min(a, b)), int(max(a, b))): v for a, b, v in rows if v > 0}


@pytest.mark.parametrize("np_", [1, 2])
def test_big_particle_between_two_small_ones(tmp_path, np_):
    fa, fb, fc = 1e-11, 2e-11, 1.5e-11
    res = H.run(three_script((fa, fb, fc), np_), tmp_path, np_=np_)
    assert res.returncode == 0, res.output[-3000:]
    pairs = dict(H.read_dump_local(tmp_path / "pairs.dump"))
    atoms = {s: rows for s, _, rows in H.read_dump_custom(tmp_path / "atoms.dump")}
    np.testing.assert_array_equal(atoms[0][:, 1], [R_SMALL, R_BIG, R_SMALL])
    film = lambda s: dict(zip(atoms[s][:, 0].astype(int), atoms[s][:, 2]))

    # 3.1: B touches two dry partners at once and offers V_f^B/2 to each
    vab, vbc = fa + fb / 2, fc + fb / 2
    b = bridges(pairs[50])
    assert b.keys() == {(1, 2), (2, 3)}
    assert b[(1, 2)] == pytest.approx(vab, rel=1e-14) and b[(2, 3)] == pytest.approx(vbc, rel=1e-14)
    assert all(abs(v) < 1e-14 * fb for v in film(50).values())

    # 3.3: A-B ruptured: A's half to its film, B's half to B's remaining bridge (N_c = 1)
    b = bridges(pairs[850])
    assert b.keys() == {(2, 3)}
    vbc2 = vbc + vab / 2
    assert b[(2, 3)] == pytest.approx(vbc2, rel=1e-14)
    f = film(850)
    assert f[1] == pytest.approx(vab / 2, rel=1e-14)
    assert abs(f[2]) < 1e-14 * fb and abs(f[3]) < 1e-14 * fb

    # B-C ruptured: no other wet contacts, V_b/2 to each film, big and small alike
    end = max(atoms)
    assert not bridges(pairs.get(end, np.zeros((0, 3))))
    f = film(end)
    np.testing.assert_allclose([f[1], f[2], f[3]], [vab / 2, vbc2 / 2, vbc2 / 2], rtol=1e-14)
    events = atoms[end][:, 4:6].sum(axis=0)
    assert events[0] == 2 and events[1] == 2
    for s, rows in atoms.items():
        assert rows[:, 2].sum() + rows[:, 3].sum() == pytest.approx(fa + fb + fc, rel=1e-14), s


# --- a polydisperse bed, stirred and compressed (3.4) --------------------------------------

KICKS = 8
D_MIN = 1.2e-3      # diameters D_MIN (1 + (1 + sin(...))/2): spread over a factor 2


def bed_script(trim=None):
    """343 particles on a 2.5 mm lattice in a fully periodic 17.5 mm box, diameters 1.2-2.4 mm
    (a position-dependent function, so the input does not depend on the number of ranks),
    film proportional to the particle volume; kicked every 1000 steps with a deterministic
    shear-like velocity field while fix deform compresses the box (about 17 % in length)."""
    cols = ("id radius f_liquidFilmVolume f_liquidBridgeShare f_liquidLost "
            "f_liquidBridgeEvents[1] f_liquidBridgeEvents[2] x y z vx vy vz")
    return (H.header(box=0.00875, boundary="p p p") + H.materials() +
            H.liquid(vmax=4e-11) + f"""
pair_style gran model hertz tangential history {H.cohesion(trim=trim)}
pair_coeff * *
timestep 3e-6
lattice sc 0.0025
create_atoms 1 box
variable d atom {D_MIN}*(1.5+0.5*sin(12345*x+23456*y+34567*z))
set atom * diameter v_d density 2500
fix integr all nve/sphere
fix dfm all deform 1 x erate -8 y erate -8 z erate -8 remap x
run 0
variable f atom 2e-11*(v_d/0.0018)^3
set group all property/atom liquidFilmVolume v_f
{H.liquid_dumps(cols)}
variable L equal lx
""" + H.stir(KICKS))


_BED: dict[tuple, tuple] = {}


def run_bed(np_, trim, tmp_path_factory):
    key = (np_, trim)
    if key not in _BED:
        wd = tmp_path_factory.mktemp(f"polybed_np{np_}_trim{trim}")
        res = H.run(bed_script(trim), wd, np_=np_)
        assert res.returncode == 0, res.output[-3000:]
        _BED[key] = (H.read_dump_custom(wd / "atoms.dump"), dict(H.read_dump_local(wd / "pairs.dump")), res)
    return _BED[key]


@pytest.mark.parametrize("np_", [1, 2])
def test_polydisperse_bed_conserves_liquid(np_, tmp_path_factory):
    atoms, pairs, res = run_bed(np_, None, tmp_path_factory)
    step0, cols, rows0 = atoms[0]
    c = {name: k for k, name in enumerate(cols)}
    radius = dict(zip(rows0[:, 0].astype(int), rows0[:, c["radius"]]))
    r = np.array(list(radius.values()))
    assert len(r) == 343 and r.max() / r.min() > 1.9 and r.max() <= 1.2e-3  # factor 2
    # the film follows the volume: the liquid is not spread evenly over the particles
    film0 = rows0[:, c["f_liquidFilmVolume"]]
    np.testing.assert_allclose(film0, 2e-11 * (2 * rows0[:, c["radius"]] / 0.0018) ** 3, rtol=1e-12)
    total0 = film0.sum()

    unequal_wet = 0
    for step, _, rows in atoms:
        film = rows[:, c["f_liquidFilmVolume"]].sum()
        share = rows[:, c["f_liquidBridgeShare"]].sum()
        assert film + share == pytest.approx(total0, rel=1e-12, abs=0), (np_, step)
        pr = pairs.get(step, np.zeros((0, 3))).reshape(-1, 3)
        wet = pr[pr[:, 2] > 0]
        # independent check: films + every bridge once (compute pair/gran/local)
        assert film + wet[:, 2].sum() == pytest.approx(total0, rel=1e-12, abs=0), (np_, step)
        assert rows[:, c["f_liquidLost"]].sum() == 0.0, (np_, step)
        ratio = [max(radius[int(a)], radius[int(b)]) / min(radius[int(a)], radius[int(b)]) for a, b, _ in wet]
        unequal_wet += sum(q > 1.5 for q in ratio)
    last = atoms[-1][2]
    assert last[:, c["f_liquidBridgeEvents[1]"]].sum() > 500  # formations
    assert last[:, c["f_liquidBridgeEvents[2]"]].sum() > 500  # ruptures
    assert unequal_wet > 50  # wet pairs with radius ratio > 1.5 were there to be checked
    rmin, _ = logged_cutoff(res.log)  # the cut-off was registered for the smallest radius
    assert rmin == pytest.approx(r.min(), rel=1e-5)


def test_polydisperse_bed_same_totals_on_two_ranks(tmp_path_factory):
    one, _, _ = run_bed(1, None, tmp_path_factory)
    two, _, _ = run_bed(2, None, tmp_path_factory)
    assert [s for s, _, _ in one] == [s for s, _, _ in two]
    for (step, cols, a), (_, _, b) in zip(one, two):
        ta = a[:, 2].sum() + a[:, 3].sum()
        tb = b[:, 2].sum() + b[:, 3].sum()
        assert ta == pytest.approx(tb, rel=1e-12), step


def test_polydisperse_bed_trimming_changes_nothing(tmp_path_factory):
    """The dry pairs dropped at each build are the ones beyond r_i + r_j + skin of their own
    radii: with unequal radii the state stays identical to the last digit to trimDryPairs off."""
    on, _, res_on = run_bed(1, None, tmp_path_factory)
    off, _, res_off = run_bed(1, 0, tmp_path_factory)
    assert [s for s, _, _ in on] == [s for s, _, _ in off]
    for (step, _, a), (_, _, b) in zip(on, off):
        assert np.array_equal(a, b), f"step {step}: state differs with trimDryPairs on vs off"
    listed_on = [int(v) for v in re.findall(r"Total # of neighbors = (\d+)", res_on.log)]
    listed_off = [int(v) for v in re.findall(r"Total # of neighbors = (\d+)", res_off.log)]
    assert sum(listed_on) < sum(listed_off)  # it did trim
