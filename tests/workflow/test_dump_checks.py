# SPDX-License-Identifier: GPL-2.0-or-later
"""Every dump checked against its run (issue 19, class 4): `wetshear cg RUN` on a damaged copy
of a real tiny run refuses with exit 2 and one line naming the defect, writes no fields, and
changes nothing outside the copy; the undamaged copy coarse-grains as before."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from bad_input import refused, snapshot
from workflow import layout
from workflow.cli.main import main

pytestmark = pytest.mark.dem


def _steps(run: Path) -> list[int]:
    return json.loads(layout.run_json(run).read_text())["dump_steps"]


def _dump(run: Path, kind: str, step: int) -> Path:
    return layout.dumps_dir(run) / f"{kind}.{step}.txt"


def _edit_rows(path: Path, fn) -> None:
    """Apply fn to the data rows (a list of lists of str) of a one-snapshot dump; the count is fixed."""
    lines = path.read_text().splitlines()
    head, rows = lines[:9], [ln.split() for ln in lines[9:]]
    rows = fn(rows)
    head[3] = str(len(rows))
    path.write_text("\n".join(head + [" ".join(r) for r in rows]) + "\n")


def delete_middle(run):
    s = _steps(run)[5]
    _dump(run, "atoms", s).unlink()
    _dump(run, "bridges", s).unlink()
    return ["missing", str(s)]


def stray_dump(run):
    s = _steps(run)[3]
    shutil.copy(_dump(run, "atoms", s), _dump(run, "atoms", s + 7))
    shutil.copy(_dump(run, "bridges", s), _dump(run, "bridges", s + 7))
    return ["stray files", str(s + 7)]


def truncated_last(run):
    p = _dump(run, "atoms", _steps(run)[-1])
    text = p.read_text()
    p.write_text(text[: len(text) // 2])
    return ["truncated", "must be whole"]


def duplicated_id(run):
    _edit_rows(_dump(run, "atoms", _steps(run)[4]), lambda rows: rows + [rows[10]])
    return ["appear more than once"]


def missing_atom(run):
    _edit_rows(_dump(run, "atoms", _steps(run)[4]), lambda rows: rows[:-1])
    return ["atoms missing from the snapshot"]


def liquid_jump(run):
    """One snapshot's films scaled by 1.001: what a snapshot of another run looks like."""
    def scale(rows):
        for r in rows:
            r[10] = repr(float(r[10]) * 1.001)
        return rows
    _edit_rows(_dump(run, "atoms", _steps(run)[7]), scale)
    return ["total liquid", "a run conserves its liquid"]


def bridge_contradiction(run):
    """A bridge volume far above the shares its two atoms hold."""
    def grow(rows):
        rows[0][9] = repr(float(rows[0][9]) * 50 + 1e-9)
        return rows
    _edit_rows(_dump(run, "bridges", _steps(run)[6]), grow)
    return ["do not belong to these atoms"]


def bridges_missing(run):
    _dump(run, "bridges", _steps(run)[8]).unlink()
    return ["bridges", "missing"]


DAMAGE = [delete_middle, stray_dump, truncated_last, duplicated_id, missing_atom, liquid_jump,
          bridge_contradiction, bridges_missing]


@pytest.fixture()
def copy_of_tiny(tiny_run, tmp_path, monkeypatch):
    root = tmp_path / "runs"
    shutil.copytree(layout.dem_dir(tiny_run), root / "tiny" / "dem")
    monkeypatch.setenv("WETSHEAR_RUNS", str(root))
    return root / "tiny"


@pytest.mark.parametrize("damage", DAMAGE, ids=[d.__name__ for d in DAMAGE])
def test_a_damaged_run_is_refused_naming_the_defect(copy_of_tiny, capsys, damage, tmp_path):
    words = damage(copy_of_tiny)
    before = snapshot(tmp_path)
    refused(capsys, ["cg", str(copy_of_tiny), "--no-progress"], words)
    assert not layout.cg_file(copy_of_tiny).exists()
    after = snapshot(tmp_path)
    changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
    assert all("/cg/" in k or k.endswith(".lock") for k in changed), changed    # at most the stage's lock


def test_a_misspelt_film_column_is_refused(copy_of_tiny, capsys):
    refused(capsys, ["cg", str(copy_of_tiny), "--no-progress", "--film-column", "f_liquidFilmVolum"],
            ["no column f_liquidFilmVolum", "run with liquid"])


def test_the_undamaged_copy_coarse_grains(copy_of_tiny, capsys):
    assert main(["cg", str(copy_of_tiny), "--no-progress"]) == 0
    import h5py
    with h5py.File(layout.cg_file(copy_of_tiny)) as f:
        assert int(f["scalars/n_snapshots"][()].sum()) == len(_steps(copy_of_tiny))
        rj = json.loads(layout.run_json(copy_of_tiny).read_text())
        total = rj["Q0"] * rj["L"] * rj["L_y"] * rj["H_bed"]
        np.testing.assert_allclose(f["scalars/liquid_total"][()], total, rtol=1e-12)


def test_a_missing_burst_dump_is_refused_by_the_micro_estimator(copy_of_tiny, capsys):
    """Half the burst dumps deleted: the hop rate would change silently; calibrate refuses."""
    assert main(["cg", str(copy_of_tiny), "--no-progress"]) == 0
    assert main(["fit", str(copy_of_tiny)]) == 0
    burst = json.loads(layout.run_json(copy_of_tiny).read_text())["burst"]["dump_steps"]
    for s in burst[1::2]:
        (layout.burst_dumps_dir(copy_of_tiny) / f"atoms.{s}.txt").unlink()
    capsys.readouterr()
    refused(capsys, ["calibrate", str(copy_of_tiny), "--estimators", "micro"], ["burst atoms snapshots are missing"])
