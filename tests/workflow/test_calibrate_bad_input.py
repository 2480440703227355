# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear calibrate RUN` on bad input: exit 2, one line naming the option or file (and the
valid range), no traceback, calibration.json neither created nor changed.  The run is the
synthetic one of wf_synthetic.py (a continuum truth in the formats of the DEM and CG stages)."""
from __future__ import annotations

import shutil

import pytest

from bad_input import refused
from wf_synthetic import make_run
from workflow import layout


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("cal_runs")
    make_run(root / "syn")
    for name, fit in (("broken", '{"W": [1, 2], "z": ['), ("shape", "[1, 2]"), ("keys", '{"W": [1]}'), ("nofit", None)):
        shutil.copytree(root / "syn", root / name)
        f = layout.fit_file(root / name)
        if fit is None:
            f.unlink()
        else:
            f.write_text(fit)
    return root


CASES = [  # id, run, options, words
    ("c-range-degenerate", "syn", ["--c-range", "1e-300,1e300"], ["--c-range 1e-300,1e300", "0.0001 <= LO < HI <= 10000",
                                                                  "6 decades"]),
    ("c-range-nan", "syn", ["--c-range", "nan,1"], ["--c-range must be two finite numbers"]),
    ("c-range-reversed", "syn", ["--c-range", "10,1"], ["LO < HI"]),
    ("c-range-too-wide", "syn", ["--c-range", "1e-3,1e4"], ["6 decades"]),
    ("c-range-one-value", "syn", ["--c-range", "3"], ["--c-range: expected two comma-separated values"]),
    ("c-range-words", "syn", ["--c-range", "a,b"], ["--c-range: expected two comma-separated numbers"]),
    ("bootstrap-negative", "syn", ["--bootstrap", "-1"], ["--bootstrap must be >= 0"]),
    ("nx-one", "syn", ["--nx", "1"], ["--nx must be >= 2"]),
    ("grid-beyond-memory", "syn", ["--nx", "100000", "--nz", "100000"], ["--nx 100000 --nz 100000 needs"]),
    ("initial", "syn", ["--initial", "zero"], ["invalid choice: 'zero'"]),
    ("profile", "syn", ["--profile", "linear"], ["invalid choice: 'linear'"]),
    ("estimators", "syn", ["--estimators", "bogus"], ["--estimators", "bogus"]),
    ("unknown-run", "norun", [], ["no run of scene 'norun'"]),
    ("unsafe-run-name", ".hidden", [], ["'.hidden'"]),
    ("no-fit", "nofit", [], ["fit.json: missing"]),
    ("fit-not-json", "broken", [], ["fit.json: not valid JSON"]),
    ("fit-a-list", "shape", [], ["fit.json: expected a JSON object"]),
    ("fit-lacks-keys", "keys", [], ["fit.json: missing or non-finite field"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_calibrate_refuses(runs, monkeypatch, capsys, case):
    _, run, opts, words = case
    monkeypatch.setenv("WETSHEAR_RUNS", str(runs))
    refused(capsys, ["calibrate", run, *opts], words, runs)
