# SPDX-License-Identifier: GPL-2.0-or-later
"""Coarse graining of real LIGGGHTS 3.8 dumps: a small dry pour of our own (stock liggghts,
no plugin) and, when the scene helper's `tiny` run works, the wetshear tiny scene."""
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from coarse_grain.bridges import BridgeColumns, read_bridges
from coarse_grain.dump_reader import expand_glob, iter_snapshots
from coarse_grain.fields import CGConfig
from coarse_grain.pipeline import coarse_grain

ROOT = Path(__file__).resolve().parents[2]
FILM = 2.0e-11  # m^3 per particle (a fix property/atom default)

POUR = """
atom_style granular
atom_modify map array
boundary p p f
newton off
communicate single vel yes
units si
region box block -0.01 0.01 -0.005 0.005 0.0 0.03 units box
create_box 1 box
neighbor 0.0004 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5.e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-5
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix zwall all wall/gran model hertz tangential history primitive type 1 zplane 0.0
fix liquidFilmVolume all property/atom liquidFilmVolume scalar yes no no {film}
fix pts all particletemplate/sphere 15485863 atom_type 1 density constant 2500 radius constant 0.0006
fix pdd all particledistribution/discrete 32452843 1 pts 1.0
region ins block -0.0095 0.0095 -0.0045 0.0045 0.002 0.028 units box
fix ins all insert/pack seed 49979693 distributiontemplate pdd insert_every once overlapcheck yes all_in yes particles_in_region 400 region ins
fix integr all nve/sphere
compute pgl all pair/gran/local pos id contactArea
thermo 2000
run 1
dump dmp all custom 2000 atoms.*.txt id type x y z vx vy vz radius mass f_liquidFilmVolume
dump dl all local 2000 bridges.*.txt c_pgl[1] c_pgl[2] c_pgl[3] c_pgl[4] c_pgl[5] c_pgl[6] c_pgl[7] c_pgl[8] c_pgl[9] c_pgl[10]
run 8000
"""


@pytest.fixture(scope="module")
def pour(tmp_path_factory, liggghts):
    d = tmp_path_factory.mktemp("pour")
    (d / "in.pour").write_text(POUR.format(film=FILM))
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    p = subprocess.run(["timeout", "-s", "KILL", "120", liggghts, "-in", "in.pour", "-log", "log.liggghts"],
                       cwd=d, capture_output=True, text=True, timeout=150, env=env)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert len(list(d.glob("atoms.*.txt"))) == 4
    return d


def test_real_dump_columns_box_and_periodic_bridges(pour):
    atoms = list(iter_snapshots(expand_glob(str(pour / "atoms.*.txt"))))
    bridges = list(iter_snapshots(expand_glob(str(pour / "bridges.*.txt"))))
    assert [a.step for a in atoms] == [b.step for b in bridges] == [2000, 4000, 6000, 8000]
    a, b = atoms[-1], bridges[-1]
    assert a.periodic == (True, True, False) and b.kind == "entries"
    assert a.n > 200 and b.n > 100
    np.testing.assert_allclose(a.column("f_liquidFilmVolume"), FILM)
    br = read_bridges(b, BridgeColumns())
    raw = b.data[:, 3:6] - b.data[:, 0:3]
    crossing = b.data[:, 8] != 0  # LIGGGHTS' periodic flag
    assert crossing.any()
    L = np.array([0.02, 0.01])
    # LIGGGHTS writes the wrapped j position: the raw branch of a periodic pair is long ...
    assert np.all(np.any(np.abs(raw[crossing, :2]) > L / 2, axis=1))
    # ... and unwrapped, every contact branch is about one diameter (touching spheres)
    length = np.linalg.norm(br.pos_j - br.pos_i, axis=1)
    assert np.all(length < 1.2e-3 * 1.001) and np.all(length > 1.0e-3)


def test_real_dump_totals_are_exact(pour):
    cfg = CGConfig(nx=80, nz=60, window=2, bridge_columns=BridgeColumns.parse("vb=10"))  # vb: contact area
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cg = coarse_grain(expand_glob(str(pour / "atoms.*.txt")), expand_glob(str(pour / "bridges.*.txt")),
                          cfg, progress=False)
    assert cg.attrs["kernel_width"] == pytest.approx(1.2e-3)
    assert cg.attrs["periodic_x"] and not cg.attrs["periodic_z"]
    n = cg.scalars["n_atoms"]
    np.testing.assert_allclose(cg.integral("Q_film"), n * FILM, rtol=1e-9)
    np.testing.assert_allclose(cg.integral("Q_bridge"), cg.scalars["bridge_total"], rtol=1e-9)
    np.testing.assert_allclose(cg.integral("rho"), cg.scalars["mass_total"], rtol=1e-9)
    np.testing.assert_allclose(cg.integral("solid_fraction"), n * 4 / 3 * np.pi * 0.6e-3 ** 3, rtol=1e-9)
    # the settled bed: a dense layer at the bottom, nothing at the top of the box
    phi = cg.fields["solid_fraction"][-1].mean(axis=1)
    assert phi[cg.z < 0.004].max() > 0.3 and phi[cg.z > 0.02].max() < 1e-6


@pytest.mark.dem
def test_tiny_scene_liquid_total_of_Q(tiny_run, tmp_path):
    """Q of the tiny wetshear run integrates to sum(film + share) of its snapshots.  The run is the
    session's real DEM (tests/conftest.py): a broken DEM or plugin fails this test, it is not skipped."""
    run = tiny_run
    out = tmp_path / "fields.h5"
    p = subprocess.run([sys.executable, "-m", "workflow.cli", "cg", str(run), "--out", str(out), "--grid", "100,30",
                        "--window", "1", "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    from coarse_grain.hdf5 import read_fields
    cg = read_fields(out)
    # independent total per snapshot straight from the dump text
    atoms = expand_glob(str(run / "dem" / "dumps" / "atoms.*.txt"))
    totals = []
    for snap in iter_snapshots(atoms):
        totals.append(snap.column("f_liquidFilmVolume").sum() + snap.column("f_liquidBridgeShare").sum())
    totals = np.array(totals)
    assert cg.t.size == totals.size
    assert np.all(totals > 0)
    np.testing.assert_allclose(cg.scalars["liquid_total"], totals, rtol=1e-9)
    inside = cg.scalars["liquid_in_domain"]
    np.testing.assert_allclose(cg.integral("Q"), inside, rtol=1e-6)
    assert np.all(inside >= 0.99 * totals)  # (almost) everything is inside the grid
    p = subprocess.run([sys.executable, "-m", "workflow.cli", "fit", str(out), "--json"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "W_top" in json.loads(p.stdout)
