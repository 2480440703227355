# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear export RUN DEST --force` replaces only a folder an earlier export wrote: never the
runs root, the run, a folder above them or a folder holding anything else (the data-loss case of
the hostile-input probe: `export tiny $WETSHEAR_RUNS --force` used to delete every run)."""
import os
import shutil
import stat
import sys
from pathlib import Path

import pytest

from workflow import layout
from workflow.reference.rederive import stage_run

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from bad_input import env_runs, refused  # noqa: E402
from workflow.cli.main import main  # noqa: E402

REF = Path(__file__).resolve().parents[2] / "validation" / "paper72"


@pytest.fixture
def root(tmp_path, monkeypatch):
    root = env_runs(monkeypatch, tmp_path / "runs")
    files = {n: REF / n for n in layout.reference_files(Path("x"))}
    run = stage_run(root, "paper72", {n: p for n, p in files.items() if n != "metrics.json"})
    layout.report_dir(run).mkdir()
    shutil.copyfile(REF / "metrics.json", layout.report_dir(run) / "metrics.json")
    (root / "other-run" / "dem").mkdir(parents=True)
    (root / "other-run" / "dem" / "complete.json").write_text("{}")
    return root


def test_force_never_deletes_what_export_did_not_write(capsys, root, tmp_path):
    stranger = tmp_path / "stranger"
    stranger.mkdir()
    (stranger / "notes.txt").write_text("mine")
    guarded = ["the runs root, a run"]
    for dest, words in ((root, guarded), (root / "paper72", guarded), (root / "other-run", guarded),
                        (tmp_path, guarded), (stranger, ["no export.json"])):
        refused(capsys, ["export", "paper72", dest, "--force", "--no-check"], words, tmp_path)


def test_force_replaces_an_earlier_export_only_while_it_holds_nothing_else(capsys, root, tmp_path):
    dest = tmp_path / "shipped"
    old = os.umask(0o077)
    try:
        assert main(["export", "paper72", str(dest), "--no-check"]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((dest / "fit.json").stat().st_mode) == 0o600            # the umask is followed
    assert main(["export", "paper72", str(dest), "--force", "--no-check"]) == 0
    (dest / "mine.txt").write_text("a file of the user's")
    refused(capsys, ["export", "paper72", dest, "--force", "--no-check"], ["mine.txt", "not written"], tmp_path)
    assert (dest / "mine.txt").read_text() == "a file of the user's"
