# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear report RUN` on bad input: exit 2, one line naming the run or file, no traceback,
no report file created or changed.  The runs are copies of the synthetic run of wf_synthetic.py
with a damaged or missing calibration stage."""
from __future__ import annotations

import shutil

import pytest

from bad_input import refused
from wf_synthetic import make_run
from workflow import layout


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("report_runs")
    make_run(root / "base")
    for name, cal, calibrated in (("nocal", None, None), ("badcal", "{", "garbage"),
                                  ("shortcal", '{"C_liq": 1.0}', "garbage"), ("calonly", '{"C_liq": 1.0}', None),
                                  ("reportfile", "{}", "garbage")):
        shutil.copytree(root / "base", root / name)
        for path, text in ((layout.calibration_file(root / name), cal), (layout.calibrated_file(root / name), calibrated)):
            if text is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
    (root / "reportfile" / "report").write_text("a file where the report folder goes")
    return root


CASES = [  # id, arguments, words
    ("unknown-run", ["norun"], ["no run of scene 'norun'"]),
    ("unsafe-name", [".x"], ["'.x'"]),
    ("two-components", ["a/b"], ["a/b: not a run directory or a scene name"]),
    ("no-calibration", ["nocal"], ["calibrated.h5: missing"]),
    ("no-calibrated-runs", ["calonly"], ["calibrated.h5: missing", "wetshear continuum RUN"]),
    ("calibration-not-json", ["badcal"], ["calibration.json: not valid JSON"]),
    ("calibration-lacks-fields", ["shortcal"], ["calibration.json: missing field"]),
    ("report-folder-is-a-file", ["reportfile"], ["report: exists and is not a directory"]),
    ("paper-and-no-paper", ["base", "--paper", "--no-paper"], ["not allowed with argument"]),
    ("unknown-option", ["base", "--pdf"], ["unrecognized arguments: --pdf"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_report_refuses(runs, monkeypatch, capsys, case):
    _, args, words = case
    monkeypatch.setenv("WETSHEAR_RUNS", str(runs))
    refused(capsys, ["report", *args], words, runs)
