# SPDX-License-Identifier: GPL-2.0-or-later
"""A hostile environment ends in one line, exit 2, not a traceback: a read-only runs root, a
scene file that is not UTF-8, a calibration.json whose C_liq is null, negative or text."""
import contextlib
import errno
import json
import os
import shutil
import subprocess
import sys
import tempfile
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


@contextlib.contextmanager
def read_only(root: Path, monkeypatch):
    """``root`` made read-only for this process, whoever runs the tests; yields how.  Another user:
    the folders' write bits removed.  Root, who writes through modes: a read-only bind mount of
    ``root`` on itself (the kernel answers EROFS), or, where mounting is not permitted (a container
    without CAP_SYS_ADMIN), every creation under ``root`` failing with EROFS as that mount would
    make it (os.open with O_CREAT or a write mode, os.mkdir, tempfile.mkstemp)."""
    if os.geteuid() != 0:
        dirs = [d for d in [root, *root.rglob("*")] if d.is_dir()]
        for d in dirs:
            d.chmod(0o555)
        try:
            yield "modes"
        finally:
            for d in dirs:
                d.chmod(0o755)
        return
    bind = subprocess.run(["mount", "--bind", str(root), str(root)], capture_output=True)
    if bind.returncode == 0:
        try:
            ro = subprocess.run(["mount", "-o", "remount,ro,bind", str(root)], capture_output=True)
            if ro.returncode == 0:
                yield "mount"
                return
        finally:
            subprocess.run(["umount", str(root)], capture_output=True)
    base = str(root.resolve())

    def under(path) -> bool:
        return os.path.realpath(os.fspath(path)).startswith(base)

    def erofs(path):
        return OSError(errno.EROFS, os.strerror(errno.EROFS), os.fspath(path))

    real_open, real_mkdir, real_mkstemp = os.open, os.mkdir, tempfile.mkstemp

    def fake_open(path, flags, *a, **k):
        if under(path) and flags & (os.O_CREAT | os.O_WRONLY | os.O_RDWR | os.O_TRUNC):
            raise erofs(path)
        return real_open(path, flags, *a, **k)

    def fake_mkdir(path, *a, **k):
        if under(path):
            raise erofs(path)
        return real_mkdir(path, *a, **k)

    def fake_mkstemp(*a, dir=None, **k):
        if dir is not None and under(dir):
            raise erofs(dir)
        return real_mkstemp(*a, dir=dir, **k)

    with monkeypatch.context() as m:
        m.setattr(os, "open", fake_open)
        m.setattr(os, "mkdir", fake_mkdir)
        m.setattr(tempfile, "mkstemp", fake_mkstemp)
        yield "EROFS"


def test_read_only_runs_root(capsys, staged, monkeypatch):
    """Runs as any user, root included (CI runs as root): see read_only."""
    root, run = staged
    with read_only(root, monkeypatch) as how:
        for argv in (["fit", "paper72"], ["calibrate", "paper72"], ["continuum", "paper72"]):
            line = refused(capsys, argv, ["cannot create"], root)
            if how != "modes":
                assert "Read-only file system" in line, (how, line)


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
