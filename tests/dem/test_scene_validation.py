# SPDX-License-Identifier: GPL-2.0-or-later
"""Bad scenes stop with one clear line naming key and value, before LIGGGHTS starts."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from workflow.dem.deck import FilmsReader, films_record, glued_positions, plan_chunks, render_chunk, Chunk
from workflow.errors import UserError
from workflow.dem.scene import DEFAULTS, load_scene, scene_from_dict

ROOT = Path(__file__).resolve().parents[2]
TINY = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new)


BAD = [
    # (replace, by, words the message must contain)
    ("diameter_m = 2.2e-3", "diameter_m = -2.2e-3", ["particles.diameter_m", "-0.0022", "negative"]),
    ("density_kg_m3 = 2000.0", "density_kg_m3 = 0.0", ["particles.density_kg_m3", "zero"]),
    ("width_dp = 20", "width_dp = -20", ["cell.width_dp", "-20"]),
    ("contact_angle_deg = 20.0", "contact_angle_deg = 90.0", ["liquid.contact_angle_deg", "90"]),
    ("timestep_fraction_tc = 0.1", "timestep_fraction_tc = 0.25", ["time.timestep_fraction_tc", "0.25"]),
    ("liquid_content_m3_m3 = 6.9e-3", "liquid_content_m3_m3 = 0.45", ["liquid.liquid_content_m3_m3", "0.45", "pores"]),
    ("periodic_length_dp = 5", "periodic_length_dp = 2.5", ["cell.periodic_length_dp", "3 d_p"]),
    ("friction = 0.5", "friction = 0.5\nfrictoin = 0.3", ["contact.frictoin", "unknown"]),
    ("[shear]", "[sheer]", ["[sheer]", "unknown section"]),
    ('mode = "full"', 'mode = "wet"', ["liquid.mode", "'wet'"]),
    ("shear_duration_s = 6.0", "", ["time.shear_duration_s", "missing"]),
]


@pytest.mark.parametrize("old,new,words", BAD, ids=[b[2][0] for b in BAD])
def test_bad_scene_fails_before_liggghts(tmp_path, old, new, words):
    scene = tmp_path / "bad.toml"
    scene.write_text(_edit(TINY, old, new))
    runs = tmp_path / "runs"
    proc = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", str(scene)],
                          cwd=ROOT, capture_output=True, text=True, timeout=60,
                          env={**os.environ, "WETSHEAR_RUNS": str(runs)})
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("wetshear dem: error: ") and str(scene) in lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not runs.exists(), "nothing may be written (LIGGGHTS must not start) for a bad scene"


def test_missing_scene_file(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", "no_such_scene"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60,
                          env={**os.environ, "WETSHEAR_RUNS": str(tmp_path)})
    assert proc.returncode == 2
    assert "no_such_scene.toml not found" in proc.stderr and "tiny" in proc.stderr


def test_defaults_fill_what_a_scene_leaves_out():
    s = scene_from_dict({"cell": {"width_dp": 20, "periodic_length_dp": 4, "fill_height_dp": 6},
                         "time": {"shear_duration_s": 1.0, "dump_interval_s": 0.1,
                                  "checkpoint_interval_s": 0.5}})
    assert s.diameter_m == DEFAULTS["particles"]["diameter_m"]
    assert s.liquid_mode == "full" and s.contact_model == "hooke"
    assert s.max_bridge_volume_m3 == pytest.approx(0.007 * s.diameter_m**3)
    assert s.width_m == pytest.approx(20 * s.diameter_m)
    assert s.thermo_interval_s == pytest.approx(0.02)


def test_both_length_spellings_rejected():
    with pytest.raises(UserError, match="given twice"):
        scene_from_dict({"cell": {"width_dp": 20, "width_m": 0.044, "periodic_length_dp": 4,
                                  "fill_height_dp": 6}})


def test_collision_time_matches_damped_oscillator():
    """t_c of the linear spring-dashpot: half period of the damped oscillator; e = exp(-zeta w0 t_c)."""
    s = load_scene("tiny")
    w0 = math.sqrt(s.normal_stiffness_N_m / s.meff_kg)
    gamma = s.gamman_per_s  # force = gamma m_eff v  ->  decay rate gamma / 2
    assert math.exp(-0.5 * gamma * s.collision_time_s) == pytest.approx(s.restitution, rel=1e-12)
    assert s.collision_time_s == pytest.approx(math.pi / math.sqrt(w0**2 - (gamma / 2) ** 2))
    assert s.timestep_s == pytest.approx(0.1 * s.collision_time_s)


def test_geometry_two_l_shaped_halves():
    s = load_scene("tiny")
    pos, typ = glued_positions(s)
    d, L = s.diameter_m, s.width_m
    assert set(np.unique(typ)) == {2, 3}
    assert np.all(pos[typ == 2, 0] < 0) and np.all(pos[typ == 3, 0] > 0)
    # mirror images: as many glued particles on each side, bottom and side walls
    assert (typ == 2).sum() == (typ == 3).sum()
    bottom = np.abs(pos[:, 0]) < 0.5 * L
    assert np.all(np.abs(pos[bottom, 2] + 0.5 * d) <= 0.5 * s.wall_roughness_dp * d + 1e-15)
    side = ~bottom
    assert np.all(np.abs(np.abs(pos[side, 0]) - 0.5 * (L + d)) <= 0.5 * s.wall_roughness_dp * d + 1e-15)
    assert pos[side, 2].max() >= s.fill_height_m + d
    assert np.all((pos[:, 1] >= 0) & (pos[:, 1] < s.periodic_length_m))


def test_q0_definition():
    """The films LIGGGHTS computes (films.liggghts) are read back exactly; Q0 = liquid / (L L_y H_bed)."""
    import dataclasses
    s = load_scene("tiny")
    reader = FilmsReader()
    row = "    7200 6.4587839685580106e-11 0.013305914990920764 688 0.00083247999999999569 "
    assert reader.feed(row) is None  # no header yet
    assert reader.feed("    Step         wsfilm         wshbed        wsnfree        wsr2sum ") is None
    films = reader.feed(row)
    assert films == {"film_volume_m3": 6.4587839685580106e-11, "H_bed_m": 0.013305914990920764, "n_free": 688}
    film, q0, h_bed = films_record(s, films)
    assert q0 == s.liquid_content_m3_m3 and h_bed == films["H_bed_m"]
    assert film * 688 == pytest.approx(q0 * s.width_m * s.periodic_length_m * h_bed, rel=1e-12)
    fixed = dataclasses.replace(s, film_volume_per_particle_m3=film, liquid_content_m3_m3=None)
    assert films_record(fixed, films)[1] == pytest.approx(q0, rel=1e-12)


def test_chunks_cover_the_run_once():
    s = load_scene("tiny")
    chunks = plan_chunks(s)
    assert chunks[0].step0 == 0 and [c.stage for c in chunks][:1] == ["fill"]
    for a, b in zip(chunks, chunks[1:]):
        assert a.step1 == b.step0
    main = [c for c in chunks if c.stage != "burst"]
    assert all(c.nsteps % s.dump_steps == 0 and c.nsteps <= s.checkpoint_steps for c in main)
    shear = [c for c in chunks if c.stage == "shear"]
    assert (shear[-1].step1 - shear[0].step0) * s.timestep_s == pytest.approx(s.shear_duration_s, abs=s.dump_interval_s)
    # the burst (dense dumps) continues the shear right after it, for burst_duration_s
    burst = [c for c in chunks if c.stage == "burst"]
    assert burst and burst[0].step0 == shear[-1].step1 and burst[-1] is chunks[-1]
    assert all(c.nsteps % s.burst_dump_steps == 0 for c in burst)
    assert (burst[-1].step1 - burst[0].step0) * s.timestep_s == pytest.approx(s.burst_duration_s, abs=s.burst_dump_interval_s)


def test_rendered_input_has_plugin_processors_and_dumps(tmp_path):
    s = load_scene("tiny")
    chunks = plan_chunks(s)
    first_shear = next(c for c in chunks if c.stage == "shear")
    from workflow.dem.deck import liquid_block
    text = render_chunk(s, first_shear, run=tmp_path, restart_in=tmp_path / "a",
                        restart_out=tmp_path / "b", liquid_block=liquid_block(s))
    assert "processors      * * 1" in text
    assert "cohesion liquid/migration" in text
    # the films from the settled bed, computed by LIGGGHTS: film = Q0 L L_y (2 <z>) / n_free
    assert ("variable        wsfilm equal 0.0+0.0069*0.044000000000000004*0.011000000000000001"
            "*v_wshbed/v_wsnfree") in text and "wshbed equal 2.0*xcm(free,z)" in text
    assert "set             group free property/atom liquidFilmVolume v_wsfilma" in text
    assert "id type x y z vx vy vz radius mass f_liquidFilmVolume f_liquidBridgeShare" in text
    assert "pair/gran/local pos id history" in text
    assert "@" not in text


@pytest.mark.parametrize("scene", sorted(p.stem for p in (ROOT / "dem_inputs" / "scenes").glob("*.toml")))
def test_every_shipped_scene_is_valid(scene):
    """Each shipped scene loads, validates and plans its chunks (no LIGGGHTS run)."""
    proc = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", scene, "--check"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "free particles" in proc.stdout and "dt =" in proc.stdout
