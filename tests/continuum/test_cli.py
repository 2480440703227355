# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear continuum` and `wetshear analytic`: JSON contract, HDF5 output, bad arguments."""
import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CMD = [sys.executable, "-m", "workflow.cli"]


def wetshear(*args):
    return subprocess.run(CMD + list(args), cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


def test_continuum_full_json_contract_and_h5(tmp_path):
    out = tmp_path / "run.h5"
    p = wetshear("continuum", "--json", "--nx", "80", "--nz", "20", "--times", "1,4.5", "--z", "3.6,5.4",
                 "--out", str(out))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["model"] == "full" and d["scheme"] == "fast" and d["wall_s"] > 0
    assert len(d["features"]) == 4                    # 2 times x 2 heights
    zs = sorted({f["z"] for f in d["features"]})
    dz = 8.0 / 20
    assert zs == pytest.approx([(round(3.6 / dz - 0.5) + 0.5) * dz, (round(5.4 / dz - 0.5) + 0.5) * dz])
    for f in d["features"]:
        assert set(f) >= {"t", "z", "W", "x_c", "phi"} and f["x_c"] > 0 and f["phi"] > 0
    assert [f["t"] for f in d["features"]] == [1.0, 1.0, 4.5, 4.5]
    assert len(d["mass"]) == 2 and d["mass"][0] == pytest.approx(d["mass"][1], rel=1e-12)
    with h5py.File(out) as h:
        assert h["Q"].shape == (2, 20, 80) and h["x"].shape == (80,) and h["z"].shape == (20,)
        assert list(h["t"][:]) == [1.0, 4.5]
        assert "d_p" in h.attrs["units"] and h.attrs["C_liq"] == 3.099 and h.attrs["scheme"] == "fast"
        assert np.sum(h["Q"][1]) * (30 / 80) * (8 / 20) == pytest.approx(d["mass"][1])
    assert not list(tmp_path.glob(".*tmp"))           # written atomically, no leftovers


def test_continuum_simplified_at_W_has_null_z_and_paper_scheme_reports_cfl():
    p = wetshear("continuum", "--json", "--W", "3", "--nx", "100", "--times", "0.5,1", "--scheme", "paper",
                 "--dt", "1e-3")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["model"] == "simplified" and d["scheme"] == "paper"
    assert all(f["z"] is None and f["W"] == 3.0 for f in d["features"]) and len(d["features"]) == 2
    assert d["cfl"] == pytest.approx(3.099 * np.sqrt(2 / np.pi) * 22.73 / 3 * np.exp(-(0.15 / 3) ** 2)
                                     * 1e-3 / 0.3 ** 2, rel=1e-9)


def test_analytic_drift_and_diffusion_json():
    p = wetshear("analytic", "drift", "--W", "3", "--times", "1,10,72", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    xc = [f["x_c"] for f in d["features"]]
    xe = [f["x_e"] for f in d["features"]]
    assert d["model"] == "drift" and np.all(np.diff(xc) > 0) and np.all(np.array(xe) <= np.array(xc))
    p = wetshear("analytic", "diffusion", "--W", "3", "--times", "1,10", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["model"] == "diffusion" and len(d["features"]) == 2


@pytest.mark.parametrize("args,needle", [
    (["continuum", "--nx", "-4"], "--nx"),
    (["continuum", "--nz", "0"], "--nz"),
    (["continuum", "--W", "0"], "--W"),
    (["continuum", "--W", "-2"], "--W"),
    (["continuum", "--times", "5,2"], "--times"),
    (["continuum", "--times", "a,b"], "--times"),
    (["continuum", "--model", "fluid"], "--model"),
    (["continuum", "--scheme", "rk4"], "--scheme"),
    (["continuum", "--z", "9"], "--z"),
    (["continuum", "--out", "x.txt"], "--out"),
    (["continuum", "--convention", "gauss"], "--convention"),
    (["continuum", "no_such_run"], "no_such_run"),
    (["analytic", "drift", "--W", "0"], "--W"),
    (["analytic", "sideways", "--W", "3"], "sideways"),
    (["analytic", "drift", "--W", "3", "--times", "3,1"], "--times"),
    (["analytic", "drift", "--W", "3", "--convention", "Paper"], "--convention"),
])
def test_bad_arguments_give_one_line_and_exit_2(args, needle):
    p = wetshear(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and needle in lines[0], p.stderr


@pytest.mark.parametrize("cmd", [["continuum"], ["analytic"]])
def test_help(cmd):
    p = wetshear(*cmd, "--help")
    assert p.returncode == 0 and "--json" in p.stdout
