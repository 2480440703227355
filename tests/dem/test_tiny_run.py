# SPDX-License-Identifier: GPL-2.0-or-later
"""The tiny scene on the real LIGGGHTS + plugin (session fixture `tiny_run`, 1 rank)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem_dumps import (BCOL, COL, TCOL, atoms, bridges, erf_centre, liquid_per_particle, run_info,
                       shear_profile, thermo)
from workflow.dem.runner import LIQUID_TOLERANCE
from workflow.layout import dem_complete

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.dem


def test_run_json_and_complete_json(tiny_run):
    info = run_info(tiny_run)
    for key in ("d_p", "density", "V", "L", "L_y", "H", "H_bed", "Q0", "dt", "shear_start_time",
                "dump_steps", "dump_times", "gravity", "liquid", "film_volume_per_particle"):
        assert info[key] is not None, key
    assert info["Q0"] == pytest.approx(0.0069)
    # Q0 as defined: total liquid / (L L_y H_bed)
    q0 = info["n_free"] * info["film_volume_per_particle"] / (info["L"] * info["L_y"] * info["H_bed"])
    assert q0 == pytest.approx(info["Q0"], rel=1e-12)
    assert 0.8 * info["H"] < info["H_bed"] < 1.2 * info["H"]
    done = json.loads(dem_complete(tiny_run).read_text())
    assert done["ranks"] == 1 and done["wall_time_s"] > 0 and done["particle_steps_per_s"] > 0
    assert done["liquid_drift_max_rel"] <= LIQUID_TOLERANCE
    # the code that ran: this checkout's commit at the run's start (what the reference export cites)
    from workflow.code_version import code_record
    here = code_record()
    assert done["code"]["commit"] == here["commit"] and done["code"]["tree_clean"] in (True, False, None)
    for s in info["dump_steps"]:
        assert (tiny_run / "dem" / "dumps" / f"atoms.{s}.txt").exists()
        assert (tiny_run / "dem" / "dumps" / f"bridges.{s}.txt").exists()


def test_steady_shear_profile(tiny_run):
    """v_y(x) near the top: -V/2 at the left wall, +V/2 at the right, sign change at the slit,
    and antisymmetric about x = 0 within the noise (scatter of block averages)."""
    x, v, blocks = shear_profile(tiny_run)
    assert np.all(v[x < -2.5] < 0) and np.all(v[x > 2.5] > 0)
    assert v[np.argmin(np.abs(x + 1.1))] < v[np.argmin(np.abs(x - 1.1))]
    assert np.all(np.abs(v[:2] + 1.0) < 0.1) and np.all(np.abs(v[-2:] - 1.0) < 0.1)
    # odd part: the far field cancels, and the fitted band centre lies at the slit within noise
    far = np.abs(x) > 5
    assert np.all(np.abs((v + v[::-1])[far]) < 0.1)
    x0, w = erf_centre(x, v)
    x0_blocks = np.array([erf_centre(x, b)[0] for b in blocks])
    # the band wanders by ~0.5 d_p between blocks in this small cell: |x0| must stay within the
    # 99 % (one-sided t, 3 degrees of freedom: 4.54) interval of the block scatter
    se = max(x0_blocks.std(ddof=1) / np.sqrt(len(blocks)), 0.1)
    assert abs(x0) < 4.54 * se, (x0, x0_blocks)
    assert 1.0 < w < 5.0  # a band of a few d_p, not a plug or a uniform shear


def test_liquid_total_constant_1_rank(tiny_run):
    th = thermo(tiny_run)
    info = run_info(tiny_run)
    wet = th[:, TCOL["step"]] >= info["shear_start_step"]
    total = th[wet, TCOL["liquid_total"]]
    ref = info["n_free"] * info["film_volume_per_particle"]
    assert len(total) > 20
    assert np.max(np.abs(total - ref)) / ref <= 1e-9
    assert np.all(th[:, TCOL["lost_total"]] == 0.0)
    # no negative film beyond round-off: a film emptied into bridges can end at -1e-26 m^3 beside
    # films of 6e-11 m^3 (the rule of coarse_grain.checks: |v| <= 1e-12 x the largest film is zero)
    assert np.all(th[wet, TCOL["film_min"]] >= -1e-12 * info["film_volume_per_particle"])


def test_dumps_hold_all_the_liquid(tiny_run):
    """Sum of films (atoms dump) + bridge volumes (bridges dump) = total liquid, at every dump."""
    info = run_info(tiny_run)
    ref = info["n_free"] * info["film_volume_per_particle"]
    vmax = info["liquid"]["max_bridge_volume"]
    for s in info["dump_steps"][:: max(1, len(info["dump_steps"]) // 5)]:
        a = atoms(tiny_run, s)
        b = bridges(tiny_run, s)
        vb = b[:, BCOL["bridge_volume"]]
        assert np.all(vb >= 0) and np.all(vb <= vmax * (1 + 1e-12))
        total = a[:, COL["f_liquidFilmVolume"]].sum() + vb.sum()
        assert total == pytest.approx(ref, rel=1e-10)
        assert liquid_per_particle(a).sum() == pytest.approx(ref, rel=1e-10)
    assert np.count_nonzero(vb) > 100  # a wet bed: many bridges


def test_liquid_leaves_the_band_centre(tiny_run):
    """After shearing, liquid per particle is below its start value in the band centre and
    above it at the band edges (shear-driven migration, docs/model.md §2-§3)."""
    info = run_info(tiny_run)
    d = info["d_p"]
    x, v, _ = shear_profile(tiny_run)
    x0, w = erf_centre(x, v)
    steps = info["dump_steps"]
    start = atoms(tiny_run, steps[0])
    free0 = start[:, COL["type"]] == 1
    q_start = liquid_per_particle(start[free0])
    film0 = info["film_volume_per_particle"]
    assert np.allclose(q_start, film0, rtol=1e-12)  # homogeneous at the start of shear
    late = np.concatenate([atoms(tiny_run, s) for s in steps[-len(steps) // 4:]])
    late = late[(late[:, COL["type"]] == 1) & (late[:, COL["z"]] > 0.2 * info["H_bed"])]
    r = np.abs(late[:, COL["x"]] / d - x0)
    q = liquid_per_particle(late) / film0
    centre, edge = q[r < 1.0], q[(r > 2.0) & (r < 4.0)]
    assert len(centre) > 100 and len(edge) > 100
    # the standard error of these means is below 0.01 (hundreds of samples of std ~ 0.1-0.2)
    assert centre.mean() < 0.95, centre.mean()
    assert edge.mean() > 1.01, edge.mean()


def test_finished_run_is_not_overwritten(tiny_run):
    before = dem_complete(tiny_run).read_text()
    proc = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", "tiny"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60,
                          env={**os.environ, "WETSHEAR_RUNS": str(tiny_run.parent)})
    assert proc.returncode == 2
    assert "finished run" in proc.stderr and "--force" in proc.stderr
    assert dem_complete(tiny_run).read_text() == before
    # --resume of a finished run does nothing and succeeds (the pipeline always passes it)
    proc = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", "tiny", "--resume"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60,
                          env={**os.environ, "WETSHEAR_RUNS": str(tiny_run.parent)})
    assert proc.returncode == 0 and "already complete" in proc.stdout
    assert dem_complete(tiny_run).read_text() == before
