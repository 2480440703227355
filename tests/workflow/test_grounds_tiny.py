# SPDX-License-Identifier: GPL-2.0-or-later
"""wetshear grounds on the real tiny run: the rupture rate per unit strain, the grains'
self-diffusion and the band's solid fraction over the quarters of the shear, with errors."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WS = [sys.executable, "-m", "workflow.cli"]

pytestmark = pytest.mark.dem


def ws(args, root):
    return subprocess.run(WS + list(map(str, args)), cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "WETSHEAR_RUNS": str(root)})


@pytest.fixture(scope="module")
def root(tiny_run, tmp_path_factory):
    root = tmp_path_factory.mktemp("grounds") / "runs"
    shutil.copytree(tiny_run / "dem", root / "tiny" / "dem")
    for st in (["cg", "tiny", "--no-progress"], ["fit", "tiny"]):
        assert ws(st, root).returncode == 0
    return root


def test_grounds_over_the_shear(root):
    r = ws(["grounds", "tiny", "--json"], root)
    assert r.returncode == 0, r.stderr
    g = json.loads(r.stdout)
    assert g == json.loads((root / "tiny" / "laws" / "grounds.json").read_text())
    q = g["quarters"]
    assert len(q) == 4 and all(b["t_s"][0] >= a["t_s"][1] - 1e-9 for a, b in zip(q, q[1:]))   # consecutive
    for row in q:
        assert row["ruptures"] > 0 and 0 < row["nu"] < 10 and 0 < row["nu_err"] < row["nu"]
        # the grains' self-diffusion per unit strain: of order 0.01-0.1 (docs/model.md §5 quotes 0.029)
        assert 1e-3 < row["k_centre"] < 0.5 and row["k_centre_err"] > 0
        assert row["gdot_centre_1_s"] > row["gdot_flank_1_s"] > 0        # the centre shears faster
    phi = g["band_solid_fraction"]
    assert 0.4 < phi["first"] < 0.7 and 0.4 < phi["last_quarter"] < 0.7


def test_grounds_without_dumps_is_one_line(root, tmp_path):
    other = tmp_path / "runs"
    shutil.copytree(root / "tiny", other / "tiny")
    for f in (other / "tiny" / "dem" / "dumps").glob("bridges.*.txt"):
        f.unlink()
    r = ws(["grounds", "tiny"], other)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "bridges" in r.stderr
