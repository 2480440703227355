# SPDX-License-Identifier: GPL-2.0-or-later
"""Shipped reference data are checked against export.json's SHA-256 before any use: a tampered
or damaged copy of validation/paper72 is refused, in one line naming the file, by
reference-report, forecast and predict, with nothing written."""
import json
import shutil
import sys
from pathlib import Path

import h5py
import pytest

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from bad_input import env_runs, refused  # noqa: E402

REF = Path(__file__).resolve().parents[2] / "validation" / "paper72"


def _scale_last_Q(d: Path):
    with h5py.File(d / "fields.h5", "r+") as f:
        f["Q"][-1] = 1.5 * f["Q"][-1]


def _overwrite_bytes(d: Path):
    p = d / "fields.h5"
    with open(p, "r+b") as f:
        f.seek(p.stat().st_size // 2)
        f.write(b"\x00" * 8)


def _edit_json(name, key, value):
    def edit(d: Path):
        p = d / name
        data = json.loads(p.read_text())
        data[key] = value
        p.write_text(json.dumps(data, indent=2))
    return edit


TAMPER = [
    ("Q x 1.5 in the last window", _scale_last_Q, "fields.h5"),
    ("8 overwritten bytes", _overwrite_bytes, "fields.h5"),
    ("calibration C_liq = 3.099", _edit_json("calibration.json", "C_liq", 3.099), "calibration.json"),
    ("edited metrics.json", _edit_json("metrics.json", "C_liq", 1.0), "metrics.json"),
    ("deleted export.json", lambda d: (d / "export.json").unlink(), "export.json"),
    ("deleted fit.json", lambda d: (d / "fit.json").unlink(), "fit.json"),
    ("a file slipped in", lambda d: (d / "extra.json").write_text("{}"), "extra.json"),
    ("a listed file made a symlink", lambda d: ((d / "run.json").unlink(), (d / "run.json").symlink_to(REF / "run.json")),
     "run.json"),
]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref") / "paper72"
    shutil.copytree(REF, d)
    return d


@pytest.mark.parametrize("what,tamper,name", TAMPER, ids=[t[0] for t in TAMPER])
def test_tampered_reference_is_refused(capsys, monkeypatch, tmp_path, pristine, what, tamper, name):
    root = env_runs(monkeypatch, tmp_path / "runs")
    copy = tmp_path / "paper72"
    shutil.copytree(pristine, copy)
    tamper(copy)
    for argv in (["reference-report", "--from", copy], ["forecast", copy, "--calibrate-until", "20"],
                 ["predict", "--quantity", "forecast", "--tolerance", "0.03", copy]):
        line = refused(capsys, argv, [name], root, copy)
        assert "SHA-256" in line or "missing" in line or "not listed" in line or "regular file" in line, line


def test_the_shipped_reference_verifies():
    from workflow.reference.verify import verify

    man = verify(REF)
    assert {"fields.h5", "calibration.json", "forecast.json"} <= {f["name"] for f in man["files"]}
