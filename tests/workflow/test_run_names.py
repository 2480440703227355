# SPDX-License-Identifier: GPL-2.0-or-later
"""A run given by name cannot reach outside the runs root (docs/workflow.md, security).

Scene files are downloaded and shared: a name is one path component of [A-Za-z0-9_.-] not
starting with '.', and the run folder it names must resolve inside $WETSHEAR_RUNS, for every
command that resolves a RUN by name, before anything is written or deleted.  A run folder
that is a symlink to somewhere else (here: a folder outside the root holding a marker file
and the inputs every stage needs) is refused by every command, and `dem run --force` does not
delete what it points to.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from bad_input import refused, snapshot
from workflow import layout
from workflow.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
TINY = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
OUTSIDE = "outside the runs root"


@pytest.fixture
def escape(tmp_path, monkeypatch):
    """runs/evil -> ../outside, which looks like a complete run (every stage's input present)."""
    runs, outside = tmp_path / "runs", tmp_path / "outside"
    monkeypatch.setenv("WETSHEAR_RUNS", str(runs))
    for p in (layout.run_json, layout.dem_complete, layout.cg_file, layout.fit_file, layout.calibration_file,
              layout.calibrated_file, layout.study_file, lambda r: layout.report_dir(r) / "metrics.json"):
        f = p(outside)
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("{}")
    (outside / "marker").write_text("keep me")
    runs.mkdir()
    (runs / "evil").symlink_to(outside, target_is_directory=True)
    return outside


COMMANDS = [["cg", "evil"], ["fit", "evil"], ["calibrate", "evil"], ["continuum", "evil"], ["study", "evil"],
            ["variants", "evil"], ["report", "evil"], ["predict", "evil", "--tolerance", "0.1"],
            ["export", "evil", "DEST"], ["render", "evil"], ["dem-settings", "evil", "evil"]]


@pytest.mark.parametrize("argv", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_symlinked_run_is_refused_by_every_command(escape, capsys, argv, tmp_path):
    argv = [str(tmp_path / "dest") if a == "DEST" else a for a in argv]
    refused(capsys, argv, ["evil", OUTSIDE], escape)


def test_force_does_not_delete_outside(escape, tmp_path, capsys):
    scene = tmp_path / "evil.toml"
    scene.write_text(TINY)
    before = snapshot(escape)
    refused(capsys, ["dem", "run", scene, "--force"], [OUTSIDE])
    refused(capsys, ["dem", "run", scene, "--check"], [OUTSIDE])
    assert snapshot(escape) == before and (escape / "marker").exists()


@pytest.mark.parametrize("name", ["../x", "a/b", ".hidden", "..", "x\ny", "", "a b", "x;rm"])
def test_run_dir_refuses_unsafe_names(name, tmp_path, monkeypatch):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    with pytest.raises(UserError):
        layout.run_dir(name)
    with pytest.raises(UserError):
        layout.validation_dir(name)


def test_run_dir_accepts_names_inside(tmp_path, monkeypatch):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    for name in ("tiny", "demo_ly4", "paper72-s3", "a.b"):
        assert layout.run_dir(name) == tmp_path / "runs" / name


@pytest.mark.parametrize("scene", ["../../../tmp/x", ".x"])
def test_reference_report_refuses_unsafe_scene(scene, capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    refused(capsys, ["reference-report", scene], ["scene name"], tmp_path)


def test_empty_runs_root_variable_is_unset(monkeypatch):
    from workflow import layout

    monkeypatch.setenv("WETSHEAR_RUNS", "")
    assert layout.runs_root() == layout.ROOT / "runs"


def test_a_name_longer_than_the_limit_is_refused_before_any_run(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    scene = tmp_path / ("s" * 150 + ".toml")
    shutil.copyfile(Path(__file__).resolve().parents[2] / "dem_inputs" / "scenes" / "tiny.toml", scene)
    refused(capsys, ["dem", "run", str(scene), "--check"], ["150 characters", "more than 100"], tmp_path)


def test_runs_root_with_white_space_is_refused_by_the_preflight(tmp_path, monkeypatch, capsys):
    root = tmp_path / "my runs"
    monkeypatch.setenv("WETSHEAR_RUNS", str(root))
    refused(capsys, ["dem", "run", "tiny", "--check"], ["white space"], tmp_path)
