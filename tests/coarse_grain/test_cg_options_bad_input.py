# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear cg` options and paths (complementing test_cg_bad_input.py, which damages the
dumps): a directory where a file is expected, a grid beyond the available memory (refused
before it is allocated), non-finite numbers, an unsafe run name.  Exit 2, one line, no
traceback, no output file created.  Synthetic dumps (cg_synth), no DEM."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from cg_synth import atoms_cols, lattice, snapshot_text, write

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "workflow"))
from bad_input import refused  # noqa: E402


@pytest.fixture
def dumps(tmp_path, monkeypatch):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    rng = np.random.default_rng(0)
    box = [(-0.01, 0.01), (0.0, 0.005), (0.0, 0.008)]
    (tmp_path / "d").mkdir()
    for s in range(2):
        p = lattice(box, 1.0e-3, jitter=0.2e-3, rng=rng)
        write(tmp_path / "d" / f"atoms.{s}.txt", snapshot_text(s, box, atoms_cols(p[:, 0], p[:, 1], p[:, 2])))
    (tmp_path / "d" / "sub").mkdir()
    (tmp_path / "out.h5").mkdir()
    return tmp_path


CASES = [  # id, arguments ("T/" = the test folder), words
    ("atoms-is-a-directory", ["--atoms", "T/d", "--out", "T/x.h5"], ["T/d: is a directory, not a file"]),
    ("atoms-glob-matches-a-directory", ["--atoms", "T/d/*", "--out", "T/x.h5"], ["T/d/sub: is a directory"]),
    ("out-is-a-directory", ["--atoms", "T/d/atoms.*.txt", "--out", "T/out.h5"], ["--out T/out.h5: is a directory"]),
    ("out-not-h5", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.txt"], ["--out: expected a .h5 file name"]),
    ("grid-beyond-memory", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--grid", "100000,100000"],
     ["--grid 100000,100000 needs", "of memory"]),
    ("n-gl-beyond-memory", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--n-gl", "100000"],
     ["--n-gl 100000", "must lie in 1 .. 64"]),
    ("n-gl-zero", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--n-gl", "0"], ["--n-gl 0"]),
    ("grid-one-value", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--grid", "100"],
     ["--grid: expected two comma-separated values"]),
    ("width-nan", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--width", "nan"],
     ["--width must be finite, got nan"]),
    ("dt-inf", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--dt", "inf"], ["--dt must be finite, got inf"]),
    ("xlim-nan", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--xlim", "nan,1"],
     ["--xlim must be two finite numbers"]),
    ("types-words", ["--atoms", "T/d/atoms.*.txt", "--out", "T/x.h5", "--types", "a,b"],
     ["--types: expected comma-separated integers"]),
    ("no-match", ["--atoms", "T/d/none.*.txt", "--out", "T/x.h5"], ["no atoms dump files match"]),
    ("unsafe-run-name", [".hidden"], ["'.hidden'"]),
    ("unknown-run", ["norun"], ["no run of scene 'norun'"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_cg_refuses(dumps, capsys, case):
    _, args, words = case
    args = [a.replace("T/", str(dumps) + "/") for a in args]
    words = [w.replace("T/", str(dumps) + "/") for w in words]
    refused(capsys, ["cg", *args, "--no-progress"], words, dumps)


def test_window_beyond_the_dumps_says_how_many_it_averaged(dumps, capsys):
    """`cg --window 1000` on 2 snapshots used to report "1 windows of 1000 snapshots"."""
    from workflow.cli.main import main

    capsys.readouterr()
    assert main(["cg", "--atoms", f"{dumps}/d/atoms.*.txt", "--out", f"{dumps}/x.h5", "--window", "1000"]) == 0
    out = capsys.readouterr().out
    assert "1 windows of up to 2 of the 2 snapshots" in out and "1000 snapshots" not in out, out
