# SPDX-License-Identifier: GPL-2.0-or-later
"""Issue 19, class 4 beyond the dumps: results that were silently wrong are refused with one
line (exit 2, nothing written): a run counted twice in an ensemble, a DEM tier scored against
itself, CG windows out of time order.  (The (2.1) fit that is not determined: tests/coarse_grain/
test_fits.py; the seeds' streams: tests/dem/test_seeds.py; the dumps: test_dump_checks.py.)"""
from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import pytest

from bad_input import env_runs, refused
from workflow import layout
from workflow.reference.rederive import stage_reference

ROOT = Path(__file__).resolve().parents[2]
REF = ROOT / "validation" / "paper72"


@pytest.mark.parametrize("argv,words", [
    (["ensemble", "tiny", "--seeds", "1,1"], ["tiny-s1 is tiny-s1 again", "counts each run once"]),
    (["ensemble", "tiny", "--seeds", "1,2", "--extra", "tiny-s2"], ["tiny-s2 is tiny-s2 again"]),
    (["ensemble", "../tiny", "--seeds", "1"], ["must be one path component"]),
    (["ensemble", "tiny", "--seeds", "0"], ["positive integers"]),
])
def test_an_ensemble_counts_each_run_once(tmp_path, monkeypatch, capsys, argv, words):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    refused(capsys, argv, words, runs)


def test_an_ensemble_sees_through_a_symlinked_name(tmp_path, monkeypatch, capsys):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    (runs / "tiny-s1").mkdir()
    (runs / "alias").symlink_to(runs / "tiny-s1")
    refused(capsys, ["ensemble", "tiny", "--seeds", "1", "--extra", "alias"], ["alias is tiny-s1 again"], runs)


@pytest.fixture()
def paper72(tmp_path, monkeypatch):
    root = env_runs(monkeypatch, tmp_path / "runs")
    run = stage_reference(root, REF)
    f = layout.cg_file(run)
    target = f.resolve()
    f.unlink()
    shutil.copyfile(target, f)        # a private copy: the test damages it
    return run


def test_a_study_does_not_score_its_run_against_itself(paper72, capsys):
    refused(capsys, ["study", str(paper72), "--dem-runs", str(paper72)], ["is RUN again"],
            layout.continuum_dir(paper72))


def test_windows_out_of_time_order_are_refused(paper72, capsys):
    with h5py.File(layout.cg_file(paper72), "r+") as f:
        t = f["t"][()]
        t[[3, 4]] = t[[4, 3]]
        f["t"][...] = t
    refused(capsys, ["calibrate", str(paper72)], ["dataset t is not increasing", "window 4"],
            layout.calibrate_dir(paper72))
