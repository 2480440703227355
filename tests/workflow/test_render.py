# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear render` (OVITO pictures of the DEM), the report's pictures section and the Q/Q0 animation.

The OVITO tests render the real tiny DEM run (tests/conftest.py) and are skipped, with the reason
shown by `pytest -ra`, where OVITO is not installed (`make viz`).  The no-OVITO path is tested by
hiding OVITO with $WETSHEAR_NO_OVITO, which the code honours.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_synthetic import make_run  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WETSHEAR = [sys.executable, "-m", "workflow.cli"]

PIL = pytest.importorskip("PIL.Image", reason="Pillow (a matplotlib dependency) is needed to decode")


def _ovito():
    """Skip (visibly) unless OVITO's Python module is importable."""
    pytest.importorskip("ovito", reason="OVITO not installed (make viz): render tests skipped")


def _cli(args, **env):
    return subprocess.run(WETSHEAR + list(args), cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env={**os.environ, **env})


def _pixels(path: Path) -> np.ndarray:
    with PIL.open(path) as im:
        im.load()
        return np.asarray(im.convert("RGB")).astype(int)


# ---- without OVITO -----------------------------------------------------------------------------

def _main(args, capsys) -> tuple[int, list[str]]:
    """`wetshear ARGS` in this process: (exit code, stderr lines)."""
    from workflow.cli.main import main

    rc = main(list(args))
    return rc, capsys.readouterr().err.strip().splitlines()


def test_render_without_ovito_exits_2_with_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WETSHEAR_NO_OVITO", "1")
    rc, lines = _main(["render", str(tmp_path), "--out", str(tmp_path / "x.png")], capsys)
    assert rc == 2
    assert len(lines) == 1, lines
    assert "make viz" in lines[0] and "pip install .[viz]" in lines[0]
    assert not (tmp_path / "x.png").exists()


def test_report_snapshots_left_out_with_the_reason(tmp_path, monkeypatch):
    from workflow.report.pictures import snapshots_html

    monkeypatch.setenv("WETSHEAR_NO_OVITO", "1")
    html = snapshots_html(tmp_path, tmp_path)
    assert "left out" in html and "make viz" in html
    assert not list(tmp_path.glob("*.png"))


# ---- bridges as bonds (no OVITO needed) ---------------------------------------------------------

@pytest.mark.dem
def test_bridge_bonds_join_touching_particles_across_the_periodic_boundary(tiny_run):
    """Every wet bridge joins two particles within the rupture distance of contact (docs/model.md §3.2),
    also the ones across the periodic y boundary: the bond's periodic image is the short way."""
    from coarse_grain.dump_reader import iter_file
    from workflow.report.render_dem import bridge_bonds, bridge_width, main_dumps

    info = json.loads((tiny_run / "dem" / "run.json").read_text())
    d = main_dumps(tiny_run)[-1]
    snap = next(iter_file(str(d.atoms)))
    ids = snap.column("id").astype(np.int64)
    pos = np.stack([snap.column(c) for c in ("x", "y", "z")], axis=1)
    topo, image, vol = bridge_bonds(d.bridges, ids, pos, snap.box, snap.periodic)
    assert len(topo) > 100 and np.all(vol > 0)
    lengths = snap.box[:, 1] - snap.box[:, 0]
    branch = pos[topo[:, 1]] + image * lengths - pos[topo[:, 0]]
    d_p = info["d_p"]
    assert np.linalg.norm(branch, axis=1).max() < 1.3 * d_p
    assert np.any(image[:, 1] != 0), "no bridge crosses the periodic boundary: the test proves nothing"
    assert np.all(image[:, [0, 2]] == 0)                       # x and z are not periodic
    vmax = info["liquid"]["max_bridge_volume"]
    assert bridge_width(vol).max() <= bridge_width(vmax) * (1 + 1e-9)
    assert bridge_width(4 / 3 * np.pi * 1e-9) == pytest.approx(2e-3)   # sphere of radius 1 mm


# ---- with OVITO ---------------------------------------------------------------------------------

@pytest.mark.dem
def test_render_png_of_the_tiny_run(tiny_run, tmp_path):
    _ovito()
    from workflow.report.render_dem import main_dumps, picture_size

    out = tmp_path / "snap.png"
    proc = _cli(["render", str(tiny_run), "--time", "1.0", "--out", str(out)])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    d = min(main_dumps(tiny_run), key=lambda d: abs(d.t_s - 1.0))
    assert f"step {d.step}" in proc.stdout
    px = _pixels(out)
    assert (px.shape[1], px.shape[0]) == picture_size()
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    n = r.size
    # the sheared bed: particles moving with the x < 0 wall (blue) and with the x > 0 wall (red),
    # and the glued wall particles (grey), each a visible part of the picture
    blue = np.count_nonzero(b > r + 60) / n
    red = np.count_nonzero(r > b + 60) / n
    grey = np.count_nonzero((abs(r - g) < 8) & (abs(g - b) < 8) & (r > 50) & (r < 210)) / n
    assert blue > 0.02 and red > 0.02 and grey > 0.01, (blue, red, grey)
    assert px.std() > 30


@pytest.mark.dem
@pytest.mark.slow
def test_render_movie_gif_has_one_frame_per_dump(tiny_run, tmp_path):
    _ovito()
    from workflow.report.render_dem import main_dumps

    stride = max(1, len(main_dumps(tiny_run)) // 2 + 1)      # two frames
    want = len(main_dumps(tiny_run)[::stride])
    out = tmp_path / "shear.gif"
    proc = _cli(["render", str(tiny_run), "--movie", "--stride", str(stride), "--out", str(out)])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with PIL.open(out) as im:
        assert im.n_frames == want


def test_render_refuses_bad_arguments_with_one_line(tmp_path, capsys):
    _ovito()
    for args, word in ((["--movie", "--out", str(tmp_path / "x.avi")], "x.avi"),
                       (["--out", str(tmp_path / "x.jpg")], "x.jpg"),
                       (["--movie", "--stride", "0"], "--stride"),
                       (["--movie", "--time", "1"], "--time"),
                       ([], "run.json")):                    # not a DEM run directory
        rc, lines = _main(["render", str(tmp_path), *args], capsys)
        assert rc == 2, (args, lines)
        assert len(lines) == 1 and word in lines[0], (args, lines)


# ---- the fields in motion -------------------------------------------------------------------

def test_fields_animation_one_frame_per_cg_window(tmp_path):
    from workflow.analysis.compare import compare_fields
    from workflow.analysis.inputs import load
    from workflow.report.animation import write_fields_animation

    run = make_run(tmp_path / "syn", times=np.linspace(0, 12, 6))
    dem = load(run)
    cmp = compare_fields(dem.x, dem.z, dem.t, dem.Q, dem.Q, dem.Lx, H=dem.H)
    gif, mp4 = write_fields_animation(dem, dem.Q, cmp, tmp_path / "rep" / "Q_fields.gif")
    with PIL.open(gif) as im:
        assert im.n_frames == dem.Q.shape[0] == 6
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")).astype(int))
    # the field changes (liquid migrates) from the first CG window to the last
    assert np.abs(frames[-1] - frames[0]).mean() > 1.0
    if mp4 is not None:
        assert mp4.stat().st_size > 1000


def test_write_gif_keeps_rare_colours(tmp_path):
    """A colour few pixels have (the top of a colour bar) keeps its palette entry in every frame."""
    from workflow.report.movie import write_gif

    rng = np.random.default_rng(0)
    frames = []
    for k in range(3):
        f = np.full((60, 80, 3), 40, np.uint8)
        f[..., 1] = rng.integers(0, 255, (60, 80))            # many greens
        f[:2, :2] = (253, 231, 37)                             # four yellow pixels (viridis' top)
        frames.append(f)
    out = write_gif(frames, tmp_path / "x.gif", fps=2)
    with PIL.open(out) as im:
        for k in range(3):
            im.seek(k)
            px = np.asarray(im.convert("RGB")).astype(int)
            assert np.abs(px[0, 0] - (253, 231, 37)).max() <= 12


def test_report_pictures_section_of_a_run_without_dumps(tmp_path):
    """A run whose dumps are gone (here: a synthetic one) still gets the animation, and the
    snapshots are left out with the reason."""
    from workflow.analysis.compare import compare_fields
    from workflow.analysis.inputs import load
    from workflow.report.pictures import pictures_section

    run = make_run(tmp_path / "syn", times=np.linspace(0, 12, 4))
    dem = load(run)
    cmp = compare_fields(dem.x, dem.z, dem.t, dem.Q, dem.Q, dem.Lx, H=dem.H)
    rdir = tmp_path / "rep"
    rdir.mkdir()
    html = pictures_section(run, rdir, dem, dem.Q, cmp)
    assert "The DEM snapshots are left out" in html
    assert 'src="data:image/gif;base64,' in html and (rdir / "Q_fields.gif").exists()
