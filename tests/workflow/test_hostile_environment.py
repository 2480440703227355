# SPDX-License-Identifier: GPL-2.0-or-later
"""A hostile environment ends in one line, exit 2, not a traceback: a read-only runs root, a
scene file that is not UTF-8, a calibration.json whose C_liq is null, negative or text."""
import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from workflow import layout
from workflow.reference.rederive import stage_run

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from bad_input import env_runs, refused  # noqa: E402

REF = Path(__file__).resolve().parents[2] / "validation" / "paper72"


@pytest.fixture
def staged(tmp_path, monkeypatch):
    root = env_runs(monkeypatch, tmp_path / "runs")
    files = {n: REF / n for n in layout.reference_files(Path("x")) if n != "metrics.json"}
    return root, stage_run(root, "paper72", files)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_runs_root(capsys, staged):
    root, run = staged
    for d in [root, *root.rglob("*")]:
        if d.is_dir():
            d.chmod(0o555)
    try:
        for argv in (["fit", "paper72"], ["calibrate", "paper72"], ["continuum", "paper72"]):
            refused(capsys, argv, ["cannot create"], root)
    finally:
        for d in [root, *root.rglob("*")]:
            if d.is_dir():
                d.chmod(0o755)


def test_lock_file_that_cannot_be_created(capsys, staged):
    """Root ignores permissions: a stage folder that is a file, or a lock path that is a folder,
    stand in for a read-only file system (open(2) fails either way)."""
    root, run = staged
    shutil.rmtree(layout.calibrate_dir(run), ignore_errors=True)
    layout.calibrate_dir(run).write_text("not a folder")
    refused(capsys, ["calibrate", "paper72"], ["not a directory"], root)
    layout.calibrate_dir(run).unlink()
    layout.lock_file(run, "calibrate").mkdir(parents=True)
    refused(capsys, ["calibrate", "paper72"], ["cannot create the lock file"], root)


@pytest.mark.parametrize("content", [b"\x00\xff\xfe binary", "# r\xe9sum\xe9\n[cell]\nwidth_dp = 30\n".encode("latin-1")])
def test_scene_file_not_utf8(capsys, tmp_path, monkeypatch, content):
    root = env_runs(monkeypatch, tmp_path / "runs")
    scene = tmp_path / "bad.toml"
    scene.write_bytes(content)
    refused(capsys, ["dem", "run", str(scene), "--check"], ["not UTF-8"], root, scene)


@pytest.mark.parametrize("value", [None, -1, 0, "3.1"])
def test_calibration_with_a_bad_C(capsys, staged, value):
    root, run = staged
    cal = layout.calibration_file(run)
    d = json.loads(cal.read_text())
    d["C_liq"] = value
    cal.write_text(json.dumps(d))
    refused(capsys, ["continuum", "paper72"], ["calibration.json", "C_liq"], root)


def test_symlinked_stage_folder_is_refused(capsys, staged, tmp_path):
    """runs/R/calibrate -> /elsewhere used to be written through."""
    root, run = staged
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.rmtree(layout.calibrate_dir(run), ignore_errors=True)
    layout.calibrate_dir(run).symlink_to(elsewhere, target_is_directory=True)
    refused(capsys, ["calibrate", "paper72"], ["symbolic link"], root, elsewhere)
    assert not any(elsewhere.iterdir())
