# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear continuum` (the standalone solver, and RUN) on bad input: exit 2, one line naming
the option and (for a physically meaningless value) the valid range, no traceback, no output
file created; grids beyond the available memory are refused before they are allocated
(workflow/memory.py)."""
from __future__ import annotations

import pytest

from bad_input import refused

HUGE = "1000000000"

CONTINUUM = [  # id, options, words ("OUT" = a file in the test's folder, "DIR" = the folder)
    ("nx-float-text", ["--nx", "1e9"], ["argument --nx: invalid int value: '1e9'"]),
    ("nx-beyond-memory", ["--nx", HUGE, "--out", "OUT"], [f"--nx {HUGE} --nz 100 needs", "available"]),
    ("nx-beyond-memory-1d", ["--model", "simplified", "--W", "3", "--nx", HUGE], [f"--nx {HUGE} needs"]),
    ("nz-beyond-memory", ["--nx", "100000", "--nz", "100000"], ["needs", "of memory"]),
    ("nx-one", ["--nx", "1"], ["--nx must be >= 2, got 1"]),
    ("nz-one", ["--nz", "1"], ["--nz must be >= 2"]),
    ("alpha-negative", ["--alpha", "-1"], ["--alpha = -1 is outside the valid range (0, 10]"]),
    ("alpha-zero", ["--alpha", "0"], ["--alpha = 0 is outside the valid range (0, 10]"]),
    ("alpha-huge", ["--alpha", "50"], ["--alpha = 50 is outside"]),
    ("W-degenerate", ["--W", "1e-300"], ["--W = 1e-300 is outside the valid range [0.1, 100]"]),
    ("W-top-degenerate", ["--W-top", "1e-300"], ["--W-top = 1e-300 is outside the valid range"]),
    ("W-min-zero", ["--W-min", "0"], ["--W-min must be positive"]),
    ("W-min-huge", ["--W-min", "1000"], ["--W-min = 1000 is outside"]),
    ("W-with-full", ["--model", "full", "--W", "3"], ["--W applies to the simplified model"]),
    ("W-and-z", ["--W", "3", "--z", "1"], ["either --W or --z"]),
    ("C-liq-nan", ["--C-liq", "nan"], ["--C-liq must be finite, got nan"]),
    ("Q0-negative", ["--Q0", "-1"], ["--Q0 = -1 must lie in [0, 1)"]),
    ("V-inf", ["--V", "inf"], ["--V must be finite, got inf"]),
    ("times-decreasing", ["--times", "2,1"], ["--times must be strictly increasing"]),
    ("times-negative", ["--times=-1,2"], ["--times must be >= 0"]),
    ("times-nan", ["--times", "1,nan"], ["--times: values must be finite"]),
    ("t-end-zero", ["--t-end", "0"], ["--t-end = 0 must lie in [1e-09, 100000]"]),
    ("theta", ["--theta", "2"], ["--theta must be in [0, 1]"]),
    ("z-above-H", ["--z", "100"], ["--z values must lie in [0, H=8]"]),
    ("scheme", ["--scheme", "euler"], ["--scheme: unknown scheme 'euler'"]),
    ("model", ["--model", "3d"], ["--model: unknown model '3d'"]),
    ("out-directory", ["--out", "DIR"], ["--out must name an HDF5 file"]),
    ("out-directory-h5", ["--out", "DIR/sub.h5"], ["--out", "is a directory"]),
    ("out-not-h5", ["--out", "DIR/x.txt"], ["--out must name an HDF5 file"]),
    ("run-with-solver-options", ["somerun", "--nx", "10"], ["--nx: options of the standalone solver"]),
]


@pytest.mark.parametrize("case", CONTINUUM, ids=[c[0] for c in CONTINUUM])
def test_continuum_refuses(tmp_path, monkeypatch, capsys, case):
    _, opts, words = case
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    (tmp_path / "sub.h5").mkdir()
    opts = [str(tmp_path / "out.h5") if o == "OUT" else o.replace("DIR", str(tmp_path)) for o in opts]
    refused(capsys, ["continuum", *opts], words, tmp_path)


def test_continuum_unknown_run(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    refused(capsys, ["continuum", "norun"], ["no run of scene 'norun'"], tmp_path)
