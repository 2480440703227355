# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear predict` on bad input: exit 2, one line naming the file or option, no traceback,
nothing written."""
from __future__ import annotations

import json

import pytest

from bad_input import refused

GOOD_STUDY = {"tiers": [{"tier": "a", "wall_s": 1.0, "error_ref": {"x_c": 0.01, "phi": 0.01, "profile": 0.01},
                         "error_dem": {"x_c": 0.01, "phi": 0.01, "profile": 0.01}}]}


@pytest.fixture
def files(tmp_path, monkeypatch):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    (tmp_path / "runs" / "nostudy" / "dem").mkdir(parents=True)
    (tmp_path / "list.json").write_text("[1, 2]")
    (tmp_path / "bad.json").write_text("{not json")
    (tmp_path / "tiers.json").write_text('{"tiers": 3}')
    (tmp_path / "study.json").write_text(json.dumps(GOOD_STUDY))
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe\x00")
    return tmp_path


CASES = [  # id, arguments ("F/" = the fixture's folder), words
    ("study-is-a-directory", ["--study", "F/", "--tolerance", "0.1"], ["--study", "is a directory"]),
    ("study-holds-a-list", ["--study", "F/list.json", "--tolerance", "0.1"], ["list.json", "expected a JSON object",
                                                                             "list"]),
    ("study-missing", ["--study", "F/none.json", "--tolerance", "0.1"], ["none.json: missing"]),
    ("study-not-json", ["--study", "F/bad.json", "--tolerance", "0.1"], ["bad.json: not valid JSON"]),
    ("study-not-utf8", ["--study", "F/binary.json", "--tolerance", "0.1"], ["binary.json: not valid JSON"]),
    ("study-tiers-not-a-list", ["--study", "F/tiers.json", "--tolerance", "0.1"], ["'tiers' missing or empty"]),
    ("tolerance-nan", ["--study", "F/study.json", "--tolerance", "nan"], ["--tolerance must be finite, got nan"]),
    ("tolerance-negative", ["--study", "F/study.json", "--tolerance", "-1"], ["--tolerance must be a finite number >= 0"]),
    ("tolerance-missing", ["--study", "F/study.json"], ["the following arguments are required: --tolerance"]),
    ("quantity", ["--study", "F/study.json", "--tolerance", "0.1", "--quantity", "mass"], ["--quantity must be one of"]),
    ("against", ["--study", "F/study.json", "--tolerance", "0.1", "--against", "paper"], ["invalid choice: 'paper'"]),
    ("no-source", ["--tolerance", "0.1"], ["give RUN or --study FILE"]),
    ("run-without-study", ["nostudy", "--tolerance", "0.1"], ["study.json: missing"]),
    ("run-unsafe-name", [".x", "--tolerance", "0.1"], ["'.x'"]),
    ("dem-settings-directory", ["--dem-settings", "F/", "--tolerance", "0.1"], ["--dem-settings", "is a directory"]),
    ("dem-settings-list", ["--dem-settings", "F/list.json", "--tolerance", "0.1"], ["expected a JSON object"]),
    ("dem-settings-and-study", ["--dem-settings", "F/study.json", "--study", "F/study.json", "--tolerance", "0.1"],
     ["not both"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_predict_refuses(files, capsys, case):
    _, args, words = case
    args = [a.replace("F/", str(files) + "/") for a in args]
    refused(capsys, ["predict", *args], words, files)
