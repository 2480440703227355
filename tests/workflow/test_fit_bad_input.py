# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear fit` on bad input: exit 2, one line, no traceback, no output created or changed.

The CG file is made by `wetshear cg` from synthetic dumps of an erf velocity profile (no DEM)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.special import erf

from bad_input import refused
from workflow.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "coarse_grain"))
from cg_synth import atoms_cols, lattice, snapshot_text, write  # noqa: E402

from workflow.cli.main import main  # noqa: E402


@pytest.fixture(scope="module")
def cg_file(tmp_path_factory):
    """fields.h5 of 4 snapshots of particles sheared with v_y = U erf(x / W)."""
    d = tmp_path_factory.mktemp("fit_cg")
    rng = np.random.default_rng(0)
    box = [(-0.03, 0.03), (0.0, 0.01), (0.0, 0.016)]
    for s in range(4):
        p = lattice(box, 1.0e-3, jitter=0.3e-3, rng=rng)
        vy = 0.02 * erf(p[:, 0] / 5e-3) + rng.normal(0, 0.004, len(p))
        write(d / f"atoms.{s * 100}.txt", snapshot_text(s * 100, box, atoms_cols(p[:, 0], p[:, 1], p[:, 2], vy=vy,
                                                                                 radius=0.45e-3)))
    out = d / "fields.h5"
    assert main(["cg", "--atoms", str(d / "atoms.*.txt"), "--out", str(out), "--grid", "120,16", "--window", "4",
                 "--width", "1e-3", "--no-progress"]) == 0
    with h5py.File(d / "other.h5", "w") as h5:  # an HDF5 file that is not a CG file
        h5["x"] = np.arange(3.0)
    (d / "text.h5").write_text("not hdf5")
    (d / "afile").write_text("")
    return out


CASES = [  # id, options after the source (FILE), words; "DIR" = the fixture's folder
    ("out-is-a-directory", ["--out", "DIR"], ["--out", "is a directory"]),
    ("gdot-is-a-directory", ["--gdot", "DIR"], ["--gdot", "is a directory"]),
    ("gdot-not-h5", ["--gdot", "DIR/g.txt"], ["--gdot", "expected a .h5 or .hdf5 file name"]),
    ("out-parent-is-a-file", ["--out", "DIR/afile/fit.json"], ["is not a directory"]),
    ("z0-nan", ["--z0", "nan"], ["--z0 must be finite, got nan"]),
    ("t-min-inf", ["--t-min", "inf"], ["--t-min must be finite, got inf"]),
    ("z-min-nan", ["--z-min", "nan", "--out", "DIR/f.json"], ["--z-min must be finite"]),
    ("bed-fraction-zero", ["--bed-fraction", "0"], ["--bed-fraction must be in (0, 1]"]),
    ("bed-fraction-above-one", ["--bed-fraction", "1.5", "--out", "DIR/f.json"], ["--bed-fraction", "1.5"]),
    ("no-window-in-range", ["--t-min", "1e9", "--out", "DIR/f.json"], ["no window with t in"]),
    ("convention", ["--convention", "other"], ["invalid choice: 'other'"]),
    ("unknown-option", ["--frobnicate"], ["unrecognized arguments: --frobnicate"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_fit_refuses(cg_file, capsys, case):
    _, opts, words = case
    d = cg_file.parent
    opts = [o.replace("DIR", str(d)) for o in opts]
    refused(capsys, ["fit", cg_file, *opts], words, d)


SOURCES = [  # id, source (relative to the fixture's folder unless absolute), words
    ("missing-file", "nope.h5", ["nope.h5: no such file"]),
    ("not-hdf5", "text.h5", ["text.h5: not an HDF5 file"]),
    ("not-a-cg-file", "other.h5", ["other.h5: not a wetshear coarse-graining file"]),
    ("unsafe-run-name", ".hidden", [".hidden"]),
    ("unknown-run", "norun", ["no run of scene 'norun'"]),
]


@pytest.mark.parametrize("case", SOURCES, ids=[c[0] for c in SOURCES])
def test_fit_refuses_sources(cg_file, capsys, monkeypatch, case):
    _, src, words = case
    d = cg_file.parent
    monkeypatch.setenv("WETSHEAR_RUNS", str(d / "runs"))
    path = str(d / src) if src.endswith(".h5") else src
    refused(capsys, ["fit", path, "--out", str(d / "f.json")], words, d)


def test_gdot_of_a_failed_band_fit_uses_the_measured_widths(cg_file, capsys):
    """Heights above --z-min too few for the (2.1) fit: --gdot takes the measured W(z) of each
    height instead, and says so in the file (W_source); the fit record says why (2.1) failed."""
    d = cg_file.parent
    assert main(["fit", str(cg_file), "--z-min", "0.014", "--out", str(d / "f.json"), "--gdot", str(d / "g.h5")]) == 0
    assert "band fit failed" in capsys.readouterr().out
    rec = json.loads((d / "f.json").read_text())
    assert rec["band_fit_ok"] is False and rec["band_fit_note"] != "ok"
    with h5py.File(d / "g.h5") as h5:
        assert h5.attrs["W_source"].startswith("measured W(z)")
        assert np.isfinite(h5["gdot"][()]).all() and h5["gdot"][()].max() > 0
