# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear cg` and `wetshear fit` on synthetic dumps: outputs, errors, serial vs mpirun -np 2."""
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from cg_synth import atoms_cols, bridge_cols, lattice, snapshot_text, write
from coarse_grain.fits import erf_profile
from coarse_grain.hdf5 import read_fields

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "workflow.cli"]
BOX = [(-0.02, 0.02), (0.0, 0.005), (0.0, 0.012)]


def cli(*args, cwd=ROOT, timeout=120, prefix=()):
    return subprocess.run(list(prefix) + CLI + [str(a) for a in args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def dumps(tmp_path_factory):
    """6 snapshots of a sheared, wet, jittered lattice with bridges (some across the y boundary)."""
    d = tmp_path_factory.mktemp("dumps")
    rng = np.random.default_rng(7)
    for k in range(6):
        step = 1000 * k
        p = lattice(BOX, 1.0e-3, jitter=0.2e-3, rng=rng)
        n = len(p)
        vy = erf_profile(p[:, 0], 0.0, 0.02, 0.0, 4e-3) + rng.normal(0, 1e-3, n)
        pairs = np.array([(i, i + 1) for i in range(0, n - 1, 3)])
        vb = rng.uniform(1e-12, 1e-11, len(pairs))
        share = np.zeros(n)
        np.add.at(share, pairs[:, 0], 0.5 * vb)
        np.add.at(share, pairs[:, 1], 0.5 * vb)
        share[p[:, 2] < 1e-3] += 2e-12  # wall bridges at the bottom
        pj = p[pairs[:, 1]].copy()
        flip = rng.random(len(pairs)) < 0.3          # write these j ends wrapped across y
        pj[flip, 1] += np.where(pj[flip, 1] > 0.0025, -0.005, 0.005)
        film = rng.uniform(0, 3e-12, n)
        write(d / f"atoms.{step}.txt", snapshot_text(step, BOX, atoms_cols(
            p[:, 0], p[:, 1], p[:, 2], vy=vy, radius=0.45e-3, film=film, share=share), flags=("ff", "pp", "ff")))
        write(d / f"bridges.{step}.txt.gz", snapshot_text(step, BOX, bridge_cols(
            p[pairs[:, 0]], pj, pairs[:, 0] + 1, pairs[:, 1] + 1, vb), kind="entries", flags=("ff", "pp", "ff")))
    return d


@pytest.fixture(scope="module")
def serial_h5(dumps, tmp_path_factory):
    out = tmp_path_factory.mktemp("cg") / "fields.h5"
    p = cli("cg", "--atoms", dumps / "atoms.*.txt", "--bridges", dumps / "bridges.*.txt.gz", "--out", out,
            "--grid", "80,24", "--window", "2", "--dt", "1e-5", "--json")
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    assert summary["windows"] == 3 and summary["snapshots"] == 6
    assert summary["Q_integral_rel_error"] < 1e-6
    return out


def test_cg_file_schema_and_exact_liquid(serial_h5):
    with h5py.File(serial_h5) as h5:
        for name in ("x", "z", "t", "Q", "Q_film", "Q_bridge", "solid_fraction", "rho", "vy", "shear_rate", "count"):
            assert name in h5, name
        assert h5["Q"].shape == (3, 24, 80)
        assert h5.attrs["window"] == 2 and h5.attrs["kernel_width"] == pytest.approx(0.9e-3)
        assert "SI" in h5.attrs["units"]
        assert json.loads(h5.attrs["atoms_sources"])[0].endswith("atoms.0.txt")
    cg = read_fields(serial_h5)
    np.testing.assert_allclose(cg.t, [500e-5, 2500e-5, 4500e-5])
    np.testing.assert_allclose(cg.integral("Q"), cg.scalars["liquid_total"], rtol=1e-9)
    np.testing.assert_allclose(cg.integral("Q_film") + cg.integral("Q_bridge"), cg.integral("Q"), rtol=1e-12)
    assert np.all(cg.scalars["wall_bridge_total"] > 0)
    # XDMF: valid XML, one grid per window, pointing into the HDF5 file
    root = ET.parse(serial_h5.with_suffix(".xdmf")).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    assert len(grids) == 3
    assert any(item.text.strip() == "fields.h5:/Q" for item in root.iter("DataItem"))


def test_fit_json_contract(serial_h5, tmp_path):
    out = tmp_path / "fit.json"
    p = cli("fit", serial_h5, "--json", "--out", out)
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    for key in ("W", "z", "W_top", "H", "alpha", "W_top_err", "H_err", "alpha_err", "W_err"):
        assert key in data
    assert len(data["W"]) == len(data["z"]) >= 5
    assert json.loads(out.read_text())["W"] == data["W"]
    g = tmp_path / "gdot.h5"
    assert cli("fit", serial_h5, "--gdot", g).returncode == 0
    with h5py.File(g) as h5:
        gd, x = h5["gdot"][()], h5["x"][()]
        assert gd.shape == (h5["z"].size, x.size) and h5.attrs["convention"] == "erf"
    # --convention paper: the paper's prefactor sqrt(2/pi) instead of 1/sqrt(pi), everything else equal
    gp = tmp_path / "gdot_paper.h5"
    assert cli("fit", serial_h5, "--gdot", gp, "--convention", "paper").returncode == 0
    with h5py.File(gp) as h5:
        assert h5.attrs["convention"] == "paper"
        np.testing.assert_allclose(h5["gdot"][()], np.sqrt(2.0) * gd, rtol=1e-12)
    p = cli("fit", serial_h5, "--gdot", tmp_path / "g3.h5", "--convention", "gauss")
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "invalid choice: 'gauss'" in p.stderr
    assert not (tmp_path / "g3.h5").exists()
    # d/dx of the fitted erf: integrates over x to the fitted velocity jump U (~0.02 m/s)
    np.testing.assert_allclose(np.trapezoid(gd, x, axis=1), np.mean(np.abs(data["U"])), rtol=2e-2)
    # W of the erf profile (4 mm) smoothed by the kernel: sqrt(W^2 + 2 w^2) in the bulk
    mid = [W for W, z in zip(data["W"], data["z"]) if 3e-3 < z < 9e-3]
    np.testing.assert_allclose(mid, np.sqrt(4e-3 ** 2 + 2 * 0.9e-3 ** 2), rtol=0.1)


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="no mpirun")
def test_mpirun_two_ranks_gives_identical_results(dumps, serial_h5, tmp_path):
    out = tmp_path / "par.h5"
    env_prefix = ["timeout", "-s", "KILL", "120", "mpirun", "-np", "2", "--oversubscribe"]
    p = subprocess.run(env_prefix + CLI + ["cg", "--atoms", str(dumps / "atoms.*.txt"), "--bridges",
                       str(dumps / "bridges.*.txt.gz"), "--out", str(out), "--grid", "80,24", "--window", "2",
                       "--dt", "1e-5", "--json"], cwd=ROOT, capture_output=True, text=True, timeout=150,
                       env={**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"})
    assert p.returncode == 0, p.stdout + p.stderr
    assert json.loads(p.stdout.strip().splitlines()[-1])["mpi_ranks"] == 2
    a, b = read_fields(serial_h5), read_fields(out)
    for name in a.fields:
        np.testing.assert_array_equal(a.fields[name], b.fields[name], err_msg=name)
    for name in a.scalars:
        np.testing.assert_array_equal(a.scalars[name], b.scalars[name], err_msg=name)


@pytest.mark.parametrize("args,message", [
    (["--atoms", "{d}/nothing.*", "--out", "{t}/o.h5"], "no atoms dump files match"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--grid", "80"], "--grid: expected two"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--grid", "1,5"], "--grid must be at least 2,2"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--width", "-1"], "--width must be > 0"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.txt"], "expected a .h5 file name"),
    (["--atoms", "{d}/atoms.*.txt", "--bridges", "{d}/bridges.*.gz", "--out", "{t}/o.h5",
      "--bridge-columns", "vb=11"], "needs column 11 but the dump has 10"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--bridge-columns", "q=1"], "unknown key 'q'"),
    (["--atoms", "{d}/bridges.*.gz", "--out", "{t}/o.h5"], "not a per-atom dump"),
    (["--atoms", "{d}/atoms.*.txt", "--bridges", "{d}/atoms.*.txt", "--out", "{t}/o.h5"], "not a `dump local`"),
    (["--out", "{t}/o.h5"], "give RUN_DIR, or --atoms"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--wall", "soft"], "--wall must be mirror or renormalise"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--window", "0"], "--window must be >= 1"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--width", "0.01"], "exceeds the z extent"),
    (["--atoms", "{d}/atoms.*.txt", "--out", "{t}/o.h5", "--zlim", "0.01,0.0"], "empty grid domain"),
])
def test_cg_bad_input_is_one_clear_line(dumps, tmp_path, args, message):
    p = cli("cg", *[a.format(d=dumps, t=tmp_path) for a in args])
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wetshear cg: error:") and message in lines[0], p.stderr
    assert not (tmp_path / "o.h5").exists()


def test_cg_missing_column_names_file_and_timestep(tmp_path):
    c = atoms_cols(np.array([0.0]), np.array([0.001]), np.array([0.005]))
    del c["vy"]
    write(tmp_path / "atoms.5.txt", snapshot_text(5, BOX, c))
    p = cli("cg", "--atoms", tmp_path / "atoms.*.txt", "--out", tmp_path / "o.h5")
    assert p.returncode == 2
    assert "atoms.5.txt: snapshot at timestep 5 (line 1): missing required column 'vy'" in p.stderr


def test_cg_mismatched_bridge_timesteps(dumps, tmp_path):
    for k in (0, 1):
        shutil.copy(dumps / f"atoms.{1000 * k}.txt", tmp_path)
    shutil.copy(dumps / "bridges.1000.txt.gz", tmp_path)
    p = cli("cg", "--atoms", tmp_path / "atoms.*.txt", "--bridges", tmp_path / "bridges.*", "--out", tmp_path / "o.h5",
            "--grid", "20,10")
    assert p.returncode == 2 and "no bridges snapshot at timestep 0" in p.stderr


def test_fit_bad_file(tmp_path):
    (tmp_path / "x.h5").write_text("not hdf5")
    p = cli("fit", tmp_path / "x.h5", "--json")
    assert p.returncode == 2 and "not an HDF5 file" in p.stderr
    p = cli("fit", tmp_path / "missing.h5")
    assert p.returncode == 2 and "missing.h5" in p.stderr


def test_half_cell_fit_matches_full_cell(dumps, serial_h5, tmp_path):
    out = tmp_path / "half.h5"
    p = cli("cg", "--atoms", dumps / "atoms.*.txt", "--bridges", dumps / "bridges.*.txt.gz", "--out", out,
            "--grid", "40,24", "--window", "2", "--half", "--no-progress", "--compress")
    assert p.returncode == 0, p.stderr
    half = read_fields(out)
    full = read_fields(serial_h5)
    with h5py.File(out) as h5:
        assert h5["Q"].compression == "gzip"
    assert half.x.min() > 0 and half.attrs["half"]
    np.testing.assert_allclose(half.integral("Q"), full.integral("Q"), rtol=1e-9)
    from coarse_grain.fits import fit_shear_band
    fh, ff = fit_shear_band(half), fit_shear_band(full)
    mid = lambda f: np.array([W for W, z in zip(f.W, f.z) if 3e-3 < z < 9e-3])  # noqa: E731
    np.testing.assert_allclose(mid(fh), mid(ff), rtol=0.02)


def test_progress_bar_on_stderr(dumps, tmp_path):
    p = cli("cg", "--atoms", dumps / "atoms.*.txt", "--out", tmp_path / "o.h5", "--grid", "20,10",
            "--window", "3", "--progress")
    assert p.returncode == 0
    bars = [line for line in p.stderr.splitlines() if line.startswith("cg [")]
    assert len(bars) >= 3 and bars[-1].startswith("cg [##############################] 6/6")
    assert "wrote" in p.stdout


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="no mpirun")
def test_mpirun_error_on_one_rank_is_reported_once(dumps, tmp_path):
    for k in range(4):
        shutil.copy(dumps / f"atoms.{1000 * k}.txt", tmp_path)
    bad = tmp_path / "atoms.3000.txt"  # window 1 (snapshots 2-3) belongs to rank 1
    lines = bad.read_text().splitlines()
    lines[12] = lines[12] + " 7"
    bad.write_text("\n".join(lines) + "\n")
    p = subprocess.run(["timeout", "-s", "KILL", "120", "mpirun", "-np", "2", "--oversubscribe"] + CLI +
                       ["cg", "--atoms", str(tmp_path / "atoms.*.txt"), "--out", str(tmp_path / "o.h5"),
                        "--grid", "20,10", "--window", "2"], cwd=ROOT, capture_output=True, text=True, timeout=150,
                       env={**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"})
    assert p.returncode != 0
    errors = [line for line in p.stderr.splitlines() if line.startswith("wetshear cg: error:")]
    assert len(errors) == 1 and "atoms.3000.txt: snapshot at timestep 3000, line 13: expected 12 columns" in errors[0]
    assert not (tmp_path / "o.h5").exists()


def test_run_dir_shortcuts_use_the_run_layout(dumps, tmp_path):
    """`wetshear cg RUN_DIR` / `wetshear fit RUN_DIR` on a run laid out like workflow.layout says."""
    run = tmp_path / "runs" / "synth"
    (run / "dem" / "dumps").mkdir(parents=True)
    for f in dumps.glob("atoms.*.txt"):
        shutil.copy(f, run / "dem" / "dumps" / f.name)
    for f in dumps.glob("bridges.*.txt.gz"):  # the layout's bridges glob is bridges.*.txt
        (run / "dem" / "dumps" / f.name[:-3]).write_bytes(__import__("gzip").decompress(f.read_bytes()))
    names = ["xi", "yi", "zi", "xj", "yj", "zj", "id_i", "id_j", "periodic", "bridge_volume"]
    (run / "dem" / "run.json").write_text(json.dumps({"dt": 2e-5, "d_p": 0.9e-3, "H": 0.008, "H_bed": 0.0085,
                                                      "V": 0.01, "L": 0.03, "shear_start_time": 0.01,
                                                      "bridges_columns": names,
                                                      "dump_steps": sorted(int(f.name.split(".")[1]) for f in
                                                                           dumps.glob("atoms.*.txt"))}))
    p = cli("cg", run, "--grid", "60,20", "--window", "3", "--json")
    assert p.returncode == 0, p.stderr
    cg = read_fields(run / "cg" / "fields.h5")
    assert (run / "cg" / "fields.xdmf").exists()
    np.testing.assert_allclose(cg.t, [1000 * 2e-5, 4000 * 2e-5])          # dt of run.json
    assert cg.attrs["z_hi"] == pytest.approx(0.0085 + 3 * 0.9e-3)          # grid up to H_bed + 3 d_p
    assert len(cg.attrs["bridges_sources"]) == 6
    assert cg.attrs["bridge_columns"] == "xi=1,yi=2,zi=3,xj=4,yj=5,zj=6,idi=7,idj=8,vb=10"
    np.testing.assert_allclose(cg.integral("Q"), cg.scalars["liquid_in_domain"], rtol=1e-9)
    # the run's wet-contact numbers: the snapshots after the shear start (t = step dt > 0.01 s)
    from coarse_grain.hdf5 import read_contacts
    nc = read_contacts(run / "cg" / "fields.h5")
    assert nc.steps == [1000, 2000, 3000, 4000, 5000] and nc.types == (1,)
    assert nc.z_edges[0] == 0 and nc.z_edges[-1] == pytest.approx(0.0085) and nc.n_wet_ends.sum() > 0
    p = cli("fit", run)
    assert p.returncode == 0, p.stderr
    fit = json.loads((run / "cg" / "fit.json").read_text())
    assert fit["z0"] == 0.0 and len(fit["W"]) > 3
    p = cli("fit", tmp_path / "runs" / "nothing")
    assert p.returncode == 2
    # a run without a liquid model (bridges_columns null): the bridge dumps are not liquid
    steps = sorted(int(f.name.split(".")[1]) for f in dumps.glob("atoms.*.txt"))
    (run / "dem" / "run.json").write_text(json.dumps({"dt": 2e-5, "bridges_columns": None, "dump_steps": steps}))
    p = cli("cg", run, "--grid", "60,20", "--out", tmp_path / "dry.h5")
    assert p.returncode == 0, p.stderr
    dry = read_fields(tmp_path / "dry.h5")
    assert dry.attrs["bridges_sources"] == [] and np.all(dry.scalars["bridge_total"] == 0)


def test_streamed_file_equals_in_memory_result(dumps, serial_h5):
    """The CLI writes window by window (FieldWriter); the in-memory API gives the same numbers."""
    from coarse_grain.bridges import BridgeColumns
    from coarse_grain.dump_reader import expand_glob
    from coarse_grain.fields import CGConfig
    from coarse_grain.pipeline import coarse_grain

    cfg = CGConfig(nx=80, nz=24, window=2, dt=1e-5, bridge_columns=BridgeColumns())
    mem = coarse_grain(expand_glob(str(dumps / "atoms.*.txt")), expand_glob(str(dumps / "bridges.*.txt.gz")),
                       cfg, progress=False)
    disk = read_fields(serial_h5)
    assert list(mem.fields) == list(disk.fields)
    for name in mem.fields:
        np.testing.assert_array_equal(mem.fields[name], disk.fields[name], err_msg=name)
    np.testing.assert_array_equal(mem.t, disk.t)
    for key in ("kernel_width", "window", "dx", "length_y", "wall_treatment"):
        assert mem.attrs[key] == disk.attrs[key]
