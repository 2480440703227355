# SPDX-License-Identifier: GPL-2.0-or-later
"""Polydisperse beds on real runs: LIGGGHTS' particle templates give the scene's radius
classes, the glued walls keep d_p, the initial liquid is shared by volume or by surface, and
the liquid is conserved; the scene checks of the size distribution."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from dem_dumps import COL, atoms, run_info
from workflow.dem.scene import SIZE_CLASSES, load_scene, scene_from_dict
from workflow.errors import UserError
from workflow.layout import dem_complete

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "dem_inputs" / "scenes" / "tiny.toml"


def _poly_tiny(extra_particles: str, initial_film: str = "volume") -> str:
    """tiny with a size distribution, 1 s of shear, no burst, stages of whole dump intervals."""
    text = TINY.read_text()
    for old, new in (("density_kg_m3 = 2000.0", "density_kg_m3 = 2000.0\n" + extra_particles),
                     ("mode = \"full\"", f"mode = \"full\"\ninitial_film = \"{initial_film}\""),
                     ("shear_duration_s = 6.0", "shear_duration_s = 1.0"),
                     ("settle_duration_s = 0.4", "settle_duration_s = 0.2"),
                     ("burst_duration_s = 0.5", "burst_duration_s = 0.0")):
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _run(tmp_path: Path, name: str, text: str) -> Path:
    scene = tmp_path / f"{name}.toml"
    scene.write_text(text)
    runs = tmp_path / "runs"
    res = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", str(scene), "--np", "1"],
                         cwd=ROOT, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "WETSHEAR_RUNS": str(runs)})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return runs / name


@pytest.mark.dem
@pytest.mark.parametrize("initial_film,power", [("volume", 3), ("surface", 2)])
def test_a_polydisperse_bed_has_the_scene_radii_and_shares_its_liquid(tmp_path, initial_film, power):
    text = _poly_tiny('size_distribution = "uniform_radius"\nradius_ratio = 2.0', initial_film)
    run = _run(tmp_path, f"poly_{initial_film}", text)
    info = run_info(run)
    scene = load_scene(str(tmp_path / f"poly_{initial_film}.toml"))
    first = atoms(run, info["dump_steps"][0])
    free = first[first[:, COL["type"]] == 1]
    glued = first[first[:, COL["type"]] != 1]
    r = free[:, COL["radius"]]
    classes = np.array([c for c, _ in scene.size_classes()])
    # every free particle has one of the template radii, every class is present in about equal
    # numbers (number-based weights), and the number-mean diameter is d_p
    nearest = np.abs(r[:, None] - classes[None, :]).min(axis=1)
    assert nearest.max() < 1e-12 * classes.max()
    counts = np.array([(np.abs(r - c) < 1e-9 * c).sum() for c in classes])
    assert len(classes) == SIZE_CLASSES and counts.min() > 0
    expect = len(r) / SIZE_CLASSES
    assert np.abs(counts - expect).max() < 4 * math.sqrt(expect) + 2
    half = 0.5 / SIZE_CLASSES                    # the classes are bin centres of r_min .. 2 r_min
    assert classes.max() / classes.min() == pytest.approx((1 + (1 - half)) / (1 + half), rel=1e-12)
    assert 2 * r.mean() == pytest.approx(info["d_p"], rel=0.03)
    np.testing.assert_allclose(glued[:, COL["radius"]], 0.5 * info["d_p"], rtol=1e-12)
    # the first shear dump: each particle's liquid (film + its bridge shares) is proportional to
    # r^3 (volume) or r^2 (surface), and the total is Q0 L L_y H_bed
    liquid = free[:, COL["f_liquidFilmVolume"]] + free[:, COL["f_liquidBridgeShare"]]
    ratio = liquid / r ** power
    assert ratio.std() / ratio.mean() < 1e-10
    total = info["Q0"] * info["L"] * info["L_y"] * info["H_bed"]
    assert liquid.sum() == pytest.approx(total, rel=1e-12)
    # conserved through the run (the runner's invariant, measured at every thermo row)
    assert json.loads(dem_complete(run).read_text())["liquid_drift_max_rel"] < 1e-12
    assert info["particles"]["size_distribution"] == "uniform_radius"
    # the time step is set by the smallest class: shorter than the monodisperse one
    assert info["dt"] < load_scene(str(TINY)).timestep_s


def test_size_classes_keep_the_mean_diameter():
    raw = tomllib.loads(TINY.read_text())
    for extra in ({"size_distribution": "uniform_radius", "radius_ratio": 2 ** (1 / 3)},
                  {"size_distribution": "uniform_radius", "radius_ratio": 2.0},
                  {"size_distribution": "lognormal", "sigma_ln": 0.25}):
        raw2 = {**raw, "particles": {**raw["particles"], **extra}}
        s = scene_from_dict(raw2, "p")
        r = np.array([c for c, _ in s.size_classes()])
        w = np.array([f for _, f in s.size_classes()])
        assert w.sum() == pytest.approx(1.0, rel=1e-15)
        assert 2 * (r * w).sum() == pytest.approx(s.diameter_m, rel=1e-12)
        assert s.particle_volume_m3 == pytest.approx((w * 4 / 3 * np.pi * r ** 3).sum(), rel=1e-12)
        assert s.particle_volume_m3 > math.pi / 6 * s.diameter_m ** 3     # <r^3> > <r>^3
    mono = scene_from_dict(raw, "m")
    assert mono.size_classes() == ((mono.radius_m, 1.0),)


def test_a_monodisperse_scene_keeps_its_digest():
    """The polydispersity keys at their defaults do not enter the digest: runs made before
    they existed still resume, and the shipped data still match their scenes."""
    raw = tomllib.loads(TINY.read_text())
    explicit = {**raw, "particles": {**raw["particles"], "size_distribution": "mono"},
                "liquid": {**raw["liquid"], "initial_film": "volume"}}
    assert scene_from_dict(explicit, "t").digest() == scene_from_dict(raw, "t").digest()
    poly = {**raw, "particles": {**raw["particles"], "size_distribution": "uniform_radius", "radius_ratio": 1.5}}
    assert scene_from_dict(poly, "t").digest() != scene_from_dict(raw, "t").digest()


BAD = [
    ({"size_distribution": "bimodal"}, "particles.size_distribution = 'bimodal' must be one of"),
    ({"size_distribution": "uniform_radius"}, "missing key particles.radius_ratio"),
    ({"size_distribution": "uniform_radius", "radius_ratio": 0.8}, "radius_ratio = 0.8 must be >= 1"),
    ({"size_distribution": "uniform_radius", "radius_ratio": 5.0}, "radius_ratio = 5.0 is above 4"),
    ({"size_distribution": "uniform_radius", "radius_ratio": "2"}, "radius_ratio = '2' must be a number"),
    ({"radius_ratio": 2.0}, "particles.radius_ratio is given, but particles.size_distribution = 'mono'"),
    ({"size_distribution": "lognormal", "radius_ratio": 2.0}, "it uses sigma_ln"),
    ({"size_distribution": "lognormal", "sigma_ln": 0.9}, "sigma_ln = 0.9 is above 0.5"),
    ({"size_distribution": "lognormal", "sigma_ln": 0.0}, "sigma_ln = 0.0 is zero"),
]


@pytest.mark.parametrize("extra,message", BAD)
def test_bad_size_distributions_are_refused_with_the_key(extra, message):
    raw = tomllib.loads(TINY.read_text())
    raw = {**raw, "particles": {**raw["particles"], **extra}}
    with pytest.raises(UserError, match=None) as exc:
        scene_from_dict(raw, "bad", "bad.toml")
    assert message in str(exc.value) and str(exc.value).startswith("bad.toml: ")


def test_a_per_particle_film_is_refused_for_a_polydisperse_bed():
    raw = tomllib.loads(TINY.read_text())
    liquid = {k: v for k, v in raw["liquid"].items() if k != "liquid_content_m3_m3"}
    raw = {**raw, "particles": {**raw["particles"], "size_distribution": "uniform_radius", "radius_ratio": 2.0},
           "liquid": {**liquid, "film_volume_per_particle_dp3": 1e-3}}
    with pytest.raises(UserError, match="a polydisperse bed"):
        scene_from_dict(raw, "bad", "bad.toml")


def test_an_unknown_initial_film_is_refused():
    raw = tomllib.loads(TINY.read_text())
    raw = {**raw, "liquid": {**raw["liquid"], "initial_film": "mass"}}
    with pytest.raises(UserError, match="liquid.initial_film = 'mass' must be one of volume, surface"):
        scene_from_dict(raw, "bad", "bad.toml")
