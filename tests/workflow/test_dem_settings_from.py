# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear dem-settings --from FILE`: the scored runs of an earlier dem_settings.json are kept,
so a new setting can be added without the old runs' DEM outputs.  Rebuilding the table from the
kept runs alone must reproduce it exactly; a damaged FILE is refused naming the file and field."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from workflow.analysis import dem_settings as ds
from workflow.atomic import json_safe

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "validation" / "dem_settings" / "dem_settings.json"


def _cli(args, tmp_path):
    env = {"PATH": "/usr/bin:/bin", "WETSHEAR_RUNS": str(tmp_path / "runs"), "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "workflow.cli", "dem-settings", *args], cwd=ROOT,
                          capture_output=True, text=True, env=env, timeout=120)


def _doc(tmp_path):
    """A small table written like `wetshear dem-settings` writes it (runs included)."""
    from tests.workflow.test_dem_settings import table

    runs = table(ly4_C=0.0160)
    doc = ds.build(runs)
    doc["runs"] = runs
    p = tmp_path / "ds.json"
    p.write_text(json.dumps(json_safe(doc)))
    return p, json_safe(doc)


def test_from_file_alone_rebuilds_the_same_table(tmp_path):
    p, doc = _doc(tmp_path)
    out = tmp_path / "again.json"
    r = _cli(["--from", str(p), "--out", str(out), "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    again = json.loads(out.read_text())
    for key in ("baseline", "scores", "axes", "settings", "runs"):
        assert again[key] == doc[key], key
    assert again["settings"]["demo_ly4-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]["within_seed_spread"] is False


@pytest.mark.skipif(not SHIPPED.exists(), reason="no shipped dem_settings.json")
def test_shipped_table_is_rebuilt_from_its_runs():
    from workflow.cli.dem_settings import read_scored_runs

    shipped = json.loads(SHIPPED.read_text())
    rebuilt = json_safe(ds.build(read_scored_runs(SHIPPED)))
    for key in ("baseline", "scores", "axes", "settings"):
        assert rebuilt[key] == shipped[key], key


def _damaged(tmp_path, edit):
    p, doc = _doc(tmp_path)
    edit(doc)
    p.write_text(json.dumps(doc) if isinstance(doc, dict) else doc)
    return p


@pytest.mark.parametrize("edit, msg", [
    (lambda d: d.update(schema="other/1"), "field 'schema'"),
    (lambda d: d.pop("runs"), "field 'runs' missing"),
    (lambda d: d["runs"][2].pop("seed"), "runs[2] lacks"),
    (lambda d: d["runs"][1].update(run=d["runs"][0]["run"]), "appears twice"),
])
def test_bad_from_file_is_refused_before_anything_is_written(tmp_path, edit, msg):
    p = _damaged(tmp_path, edit)
    out = tmp_path / "out.json"
    r = _cli(["--from", str(p), "--out", str(out)], tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert lines[0].startswith("wetshear dem-settings: error: ") and msg in lines[0] and str(p) in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("make, msg", [
    (lambda t: t / "nothing.json", "missing"),
    (lambda t: t, "is a directory"),
    (lambda t: (t / "bad.json").write_text("{no") and t / "bad.json", "not valid JSON"),
])
def test_unreadable_from_file(tmp_path, make, msg):
    p = make(tmp_path)
    r = _cli(["--from", str(p)], tmp_path)
    assert r.returncode == 2 and msg in r.stderr and str(p) in r.stderr


def test_nothing_to_score(tmp_path):
    r = _cli([], tmp_path)
    assert r.returncode == 2 and "give at least one RUN, or --from FILE" in r.stderr
