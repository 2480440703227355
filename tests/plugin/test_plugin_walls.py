# SPDX-License-Identifier: GPL-2.0-or-later
"""Particle-wall bridges (docs/model.md §3.1-§3.2) with a primitive plane and a small STL mesh.

One particle is pushed onto the plane z = 0 and pulled back (`fix move linear`): the wall
bridge takes the film up to V_max on contact, the force on the particle follows Willett's
formula with r = 2R while separated, the bridge ruptures at s_c and (the wall holding no
liquid) returns to the particle's film.  liquidBridgeShare holds the whole wall bridge.
"""
from __future__ import annotations

import numpy as np
import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

R, V, DT = 1e-3, 0.25, 1e-6
GAMMA, THETA_DEG = 0.072, 20.0
THETA = np.deg2rad(THETA_DEG)

STL = """solid plane
facet normal 0 0 1
outer loop
vertex -0.005 -0.005 0
vertex 0.005 -0.005 0
vertex 0.005 0.005 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex -0.005 -0.005 0
vertex 0.005 0.005 0
vertex -0.005 0.005 0
endloop
endfacet
endsolid plane
"""


def script(kind, film, vmax):
    if kind == "primitive":
        wall = "fix wall all wall/gran model hertz tangential history cohesion liquid/migration primitive type 1 zplane 0.0"
    else:
        wall = ("fix plane all mesh/surface file plane.stl type 1\n"
                "fix wall all wall/gran model hertz tangential history cohesion liquid/migration mesh n_meshes 1 meshes plane")
    return (H.header(box=0.006, boundary="f f f", skin=0.0006) + H.materials() + H.liquid(gamma=GAMMA, theta=THETA_DEG, vmax=vmax) + f"""
pair_style gran model hertz tangential history cohesion liquid/migration
pair_coeff * *
{wall}
timestep {DT}
create_atoms 1 single 0.002 -0.001 {R + 1e-5}
set atom * diameter {2 * R} density 2500
run 0
set atom 1 property/atom liquidFilmVolume {film}
dump da all custom 1 atoms.dump id x y z fx fy fz f_liquidFilmVolume f_liquidBridgeShare
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
fix mv all move linear 0 0 -{V}
run 100
unfix mv
fix mv all move linear 0 0 {V}
run 2000
""")


@pytest.mark.parametrize("kind", ["primitive", "mesh"])
@pytest.mark.parametrize("film,vmax", [(3e-11, 8e-11), (1e-10, 4e-11)], ids=["all", "capped"])
def test_wall_bridge_forms_pulls_and_ruptures(tmp_path, kind, film, vmax):
    res = H.run(script(kind, film, vmax), tmp_path, files={"plane.stl": STL})
    assert res.returncode == 0, res.output[-3000:]
    atoms = {s: rows[0] for s, _, rows in H.read_dump_custom(tmp_path / "atoms.dump")}
    steps = sorted(atoms)
    z = np.array([atoms[s][3] for s in steps])
    fz = np.array([atoms[s][6] for s in steps])
    vf = np.array([atoms[s][7] for s in steps])
    share = np.array([atoms[s][8] for s in steps])
    gap = z - R
    vb = min(film, vmax)
    wet = np.flatnonzero(share > 0)
    assert len(wet), "no wall bridge formed"
    first, last = wet[0], wet[-1]
    assert gap[first] <= 0 and (gap[:first] > 0).all()           # forms on contact
    assert share[first] == pytest.approx(vb, rel=1e-15)           # whole bridge in the share
    assert vf[first] == pytest.approx(film - vb, rel=1e-14, abs=1e-30)
    np.testing.assert_allclose(vf + share, film, rtol=1e-15)      # conservation every step
    # Willett with r = 2R while separated (force from the wall only: a single particle)
    sep = (np.arange(len(steps)) > first) & (np.arange(len(steps)) <= last) & (gap > 0)
    assert sep.sum() > 100
    np.testing.assert_allclose(fz[sep], -H.willett(gap[sep], vb, 2 * R, GAMMA, THETA), rtol=1e-10)
    # rupture exactly at s_c, then the film holds everything and the force is gone
    sc = H.rupture_distance(vb, THETA)
    assert gap[last] <= sc < gap[last + 1]
    assert vf[-1] == pytest.approx(film, rel=1e-15) and share[-1] == 0.0
    assert (fz[last + 1:] == 0.0).all()


def test_primitive_wall_needs_skin_beyond_rupture_distance(tmp_path):
    """LIGGGHTS' primitive wall lists particles within the neighbour skin only: refused."""
    text = script("primitive", 3e-11, 8e-11).replace("neighbor 0.0006 bin", "neighbor 0.0002 bin")
    res = H.run(text, tmp_path)
    assert res.returncode != 0
    assert "use a neighbor skin >=" in res.output


POUR = """
pair_style gran model hertz tangential history cohesion liquid/migration
pair_coeff * *
fix floor all wall/gran model hertz tangential history cohesion liquid/migration primitive type 1 zplane -0.006
fix plane all mesh/surface file plane.stl type 1 move 0 0 0.005
fix roof all wall/gran model hertz tangential history cohesion liquid/migration mesh n_meshes 1 meshes plane
timestep 5e-6
lattice sc 0.00215
region fill block -0.006 0.006 -0.006 0.006 -0.005 0.004 units box
create_atoms 1 region fill
set atom * diameter 0.002 density 2500
fix integr all nve/sphere
fix grav all gravity 9.81 vector 0 0 -1
run 0
set group all property/atom liquidFilmVolume 2e-11
variable vx atom 0.3*sin(2*PI*(y+0.37*z)/0.012)
variable vy atom 0.3*sin(2*PI*(z+0.53*x)/0.012)
variable vz atom 0.6*sin(2*PI*(x+0.71*y)/0.012)
velocity all set v_vx v_vy v_vz
dump da all custom 250 atoms.dump id f_liquidFilmVolume f_liquidBridgeShare f_liquidLost f_liquidBridgeEvents[1] f_liquidBridgeEvents[2] f_liquidWallBridge z
dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
run 3000
"""


@pytest.mark.parametrize("np_", [1, 2])
def test_wet_assembly_between_walls_conserves_liquid(tmp_path, np_):
    """Wet particles thrown between a primitive floor and an STL roof (z = 5 mm), periodic
    in x and y: pair and wall bridges form and rupture, the total stays constant."""
    text = (H.header(box=0.006, boundary="p p f", processors="2 1 1" if np_ == 2 else None, skin=0.0006)
            + H.materials() + H.liquid(vmax=4e-11) + POUR)
    stl = STL.replace("0.005", "0.006").replace("-0.006", "-0.006")
    res = H.run(text, tmp_path, np_=np_, files={"plane.stl": stl})
    assert res.returncode == 0, res.output[-3000:]
    frames = H.read_dump_custom(tmp_path / "atoms.dump")
    n = len(frames[0][2])
    for step, _, rows in frames:
        assert rows[:, 1].sum() + rows[:, 2].sum() == pytest.approx(n * 2e-11, rel=1e-12), step
        assert rows[:, 3].sum() == 0.0
    events = frames[-1][2][:, 4:6].sum(axis=0)
    assert events[0] > 150 and events[1] > 50
    # wall bridges at the floor and at the roof, at some time
    wall = [(rows[:, 6] > 0) for _, _, rows in frames]
    z = [rows[:, 7] for _, _, rows in frames]
    assert any((w & (zz < -0.004)).any() for w, zz in zip(wall, z))
    assert any((w & (zz > 0.003)).any() for w, zz in zip(wall, z))


def resume_script(wall: str, procs: str = "") -> str:
    """Input that resumes the wall scene from wall.restart with the wall fix(es) `wall`
    (LIGGGHTS restarts hold no pair or wall settings) and runs the last 1600 steps."""
    return ("atom_modify map array\nnewton off\ncommunicate single vel yes\n" + procs + "read_restart wall.restart\n"
            "neighbor 0.0006 bin\nneigh_modify delay 0\n" + H.materials() + H.liquid(gamma=GAMMA, theta=THETA_DEG, vmax=8e-11)
            + f"pair_style gran model hertz tangential history cohesion liquid/migration\npair_coeff * *\n{wall}\n"
            f"timestep {DT}\n"
            "dump da all custom 1 atoms_b.dump id x y z fx fy fz f_liquidFilmVolume f_liquidBridgeShare\n"
            'dump_modify da format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"\n'
            f"fix mv all move linear 0 0 {V}\nrun 1600\n")


def test_wall_bridge_survives_restart(tmp_path):
    """A primitive-wall bridge written by write_restart while stretched is restored by
    read_restart (wall history + per-atom properties) and ruptures at the same step."""
    full = script("primitive", 3e-11, 8e-11).replace("run 2000", "run 400\nrun 1600")
    first = script("primitive", 3e-11, 8e-11).replace("run 2000", "run 400\nwrite_restart wall.restart")
    resume = resume_script("fix wall all wall/gran model hertz tangential history cohesion liquid/migration "
                           "primitive type 1 zplane 0.0")
    a = H.run(full, tmp_path / "a")
    assert a.returncode == 0, a.output[-3000:]
    b = H.run(first, tmp_path / "b")
    assert b.returncode == 0, b.output[-3000:]
    b2 = H.run(resume, tmp_path / "b")
    assert b2.returncode == 0, b2.output[-3000:]
    ra = {s: r[0] for s, _, r in H.read_dump_custom(tmp_path / "a" / "atoms.dump")}
    rb = {s: r[0] for s, _, r in H.read_dump_custom(tmp_path / "b" / "atoms_b.dump")}
    mid = 500
    assert ra[mid][8] == pytest.approx(3e-11, rel=1e-15) and rb[mid][8] == ra[mid][8]  # wet at the restart
    assert rb[mid][6] == pytest.approx(ra[mid][6], rel=1e-12)                           # same Willett force
    rupt_a = min(s for s in ra if s > mid and ra[s][8] == 0.0)
    rupt_b = min(s for s in rb if s > mid and rb[s][8] == 0.0)
    assert rupt_a == rupt_b
    assert rb[max(rb)][7] == pytest.approx(3e-11, rel=1e-15)


def test_dry_primitive_wall_beside_a_wet_mesh_needs_no_large_skin(tmp_path):
    """The skin rule applies only to primitive walls that use liquid/migration."""
    text = script("mesh", 3e-11, 8e-11).replace("neighbor 0.0006 bin", "neighbor 0.0002 bin")
    text = text.replace("timestep", "fix side all wall/gran model hertz tangential history primitive type 1 xplane -0.005\ntimestep", 1)
    res = H.run(text, tmp_path, files={"plane.stl": STL})
    assert res.returncode == 0, res.output[-3000:]


@pytest.mark.parametrize("np_", [1, 2])
def test_mesh_wall_bridge_survives_restart(tmp_path, np_):
    """An STL-mesh-wall bridge written by write_restart while stretched is restored by
    read_restart (mesh contact history + per-atom properties): same bridge liquid, same
    Willett force, rupture at the same step, same total liquid afterwards."""
    procs = "processors 2 1 1\n" if np_ == 2 else ""
    base = script("mesh", 3e-11, 8e-11).replace("units si\n", "units si\n" + procs)
    full = base.replace("run 2000", "run 400\nrun 1600")
    first = base.replace("run 2000", "run 400\nwrite_restart wall.restart")
    resume = resume_script("fix plane all mesh/surface file plane.stl type 1\n"
                           "fix wall all wall/gran model hertz tangential history cohesion liquid/migration "
                           "mesh n_meshes 1 meshes plane", procs)
    files = {"plane.stl": STL}
    a = H.run(full, tmp_path / "a", np_=np_, files=files)
    assert a.returncode == 0, a.output[-3000:]
    b = H.run(first, tmp_path / "b", np_=np_, files=files)
    assert b.returncode == 0, b.output[-3000:]
    b2 = H.run(resume, tmp_path / "b", np_=np_, files=files)
    assert b2.returncode == 0, b2.output[-3000:]
    ra = {s: r[0] for s, _, r in H.read_dump_custom(tmp_path / "a" / "atoms.dump")}
    rb = {s: r[0] for s, _, r in H.read_dump_custom(tmp_path / "b" / "atoms_b.dump")}
    mid = 500
    assert min(rb) == mid
    assert ra[mid][3] - R > 0                                                            # stretched, not touching
    assert ra[mid][8] == pytest.approx(3e-11, rel=1e-15) and rb[mid][8] == ra[mid][8]  # wet at the restart
    assert rb[mid][7] == ra[mid][7]                                                      # film unchanged
    assert ra[mid][6] < 0 and rb[mid][6] == pytest.approx(ra[mid][6], rel=1e-12)       # same Willett force
    common = sorted(set(ra) & set(rb))
    assert len(common) == 1601
    np.testing.assert_allclose([rb[s][8] for s in common], [ra[s][8] for s in common], rtol=1e-15, atol=0)
    np.testing.assert_allclose([rb[s][7] for s in common], [ra[s][7] for s in common], rtol=1e-15, atol=0)
    rupt_a = min(s for s in ra if s > mid and ra[s][8] == 0.0)
    rupt_b = min(s for s in rb if s > mid and rb[s][8] == 0.0)
    assert rupt_a == rupt_b < max(rb)
    for s in common:                                                                     # total liquid conserved
        assert rb[s][7] + rb[s][8] == pytest.approx(3e-11, rel=1e-15), s
    assert rb[max(rb)][7] == pytest.approx(3e-11, rel=1e-15) and rb[max(rb)][8] == 0.0
