# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear dem run SCENE --check` on scenes that LIGGGHTS would refuse, that would not run as
asked, or that do not fit the machine (workflow/dem/preflight.py): exit 2, one line naming the
scene file and the key, no traceback, and nothing written (no run folder).  The same checks run
at the start of a real run; the shipped scenes pass them and print the estimate."""
from __future__ import annotations

from pathlib import Path

import pytest

from bad_input import env_runs, refused
from workflow.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
TINY = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()


def _edit(*pairs):
    text = TINY
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new)
    return text


# id, scene text, extra options, words of the one error line
CASES = [
    ("dump-longer-than-shear", _edit(("dump_interval_s = 0.2", "dump_interval_s = 100")), [],
     ["time.shear_duration_s = 6.0 s becomes 100 s", "longer than the 6 s asked for"]),
    ("timestep-1e-12-tc", _edit(("timestep_fraction_tc = 0.1", "timestep_fraction_tc = 1e-12")), [],
     ["time.timestep_fraction_tc = 1e-12", "[0.001, 0.2]"]),
    ("cell-1e9-dp", _edit(("width_dp = 20", "width_dp = 1e9")), [], ["particles", "memory", "available"]),
    ("checkpoint-below-dump", _edit(("checkpoint_interval_s = 1.0", "checkpoint_interval_s = 0.1")), [],
     ["time.checkpoint_interval_s = 0.1 s becomes 0.20006 s", "5 % off"]),
    ("shear-rounded-up", _edit(("shear_duration_s = 6.0", "shear_duration_s = 0.3")), [],
     ["time.shear_duration_s = 0.3 s becomes 0.4"]),
    ("fill-settle-rounded-up", _edit(("dump_interval_s = 0.2", "dump_interval_s = 1.0"),
                                     ("shear_duration_s = 6.0", "shear_duration_s = 5.9")), [],
     ["time.fill_duration_s + time.settle_duration_s = 0.6 s become 1.9999 s", "of the whole run"]),
    ("thermo-below-dt", _edit(("dump_interval_s = 0.2", "dump_interval_s = 0.2\nthermo_interval_s = 1e-6")), [],
     ["time.thermo_interval_s = 1e-06 s becomes"]),
    ("burst-rounded-up", _edit(("burst_dump_interval_s = 0.01", "burst_dump_interval_s = 0.3")), [],
     ["time.burst_duration_s = 0.5 s becomes"]),
    ("walls-jump", _edit(("velocity_m_s = 0.018", "velocity_m_s = 1000.0")), [],
     ["shear.velocity_m_s = 1000.0", "neighbour skin"]),
    ("float-overflow", _edit(("diameter_m = 2.2e-3", "diameter_m = 1e200")), [], ["particles.diameter_m = 1e+200 lies outside"]),
    ("interval-beyond-32-bit", _edit(("checkpoint_interval_s = 1.0", "checkpoint_interval_s = 1e6")), [],
     ["time.checkpoint_interval_s = 1000000.0", "32-bit"]),
    ("too-many-chunks", _edit(("shear_duration_s = 6.0", "shear_duration_s = 200000.0")), [],
     ["LIGGGHTS processes", "checkpoint interval"]),
    ("disk", _edit(("shear_duration_s = 6.0", "shear_duration_s = 20000000.0"),
                   ("dump_interval_s = 0.2", "dump_interval_s = 1.0"), ("checkpoint_interval_s = 1.0",
                                                                         "checkpoint_interval_s = 10000.0")), [],
     ["dumps and checkpoints", "free under"]),
    ("name-escapes", 'name = "../../../tmp/x"\n' + TINY, [], ["scene name", "'../../../tmp/x'"]),
    ("name-two-components", 'name = "a/b"\n' + TINY, [], ["scene name", "'a/b'"]),
    ("name-hidden", 'name = ".hidden"\n' + TINY, [], ["scene name", "not start with '.'"]),
    ("name-not-a-string", "name = 42\n" + TINY, [], ["scene name", "42"]),
    ("name-newline", 'name = "x\\nshell touch PWNED"\n' + TINY, [], ["scene name"]),
    ("ranks-zero", TINY, ["--np", "0"], ["--np 0"]),
    ("seed-zero", TINY, ["--seed", "0"], ["--seed 0"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_check_refuses(tmp_path, monkeypatch, capsys, case):
    _, text, extra, words = case
    runs = tmp_path / "runs"
    monkeypatch.setenv("WETSHEAR_RUNS", str(runs))
    scene = tmp_path / "bad.toml"
    scene.write_text(text)
    line = refused(capsys, ["dem", "run", scene, "--check", *extra], words, tmp_path)
    if not extra:
        assert str(scene) in line
    assert not runs.exists(), "nothing may be written for a refused scene"


def test_bad_file_name_is_refused(tmp_path, monkeypatch, capsys):
    """Without a `name` key the file name becomes the run folder: it must be a safe name too."""
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "runs"))
    scene = tmp_path / "two words.toml"
    scene.write_text(TINY)
    refused(capsys, ["dem", "run", scene, "--check"], ["scene name (the file name)", "'two words'"], tmp_path)


def test_real_run_refused_before_the_folder_is_written(tmp_path, monkeypatch, capsys):
    """The checks of --check run at the start of a real run: a 1e9 d_p cell writes nothing."""
    runs = tmp_path / "runs"
    monkeypatch.setenv("WETSHEAR_RUNS", str(runs))
    scene = tmp_path / "huge.toml"
    scene.write_text(_edit(("width_dp = 20", "width_dp = 1e9")))
    refused(capsys, ["dem", "run", scene], ["memory"], tmp_path)
    assert not runs.exists()


@pytest.mark.parametrize("name", ["tiny", "demo", "paper72", "paper"])
def test_shipped_scenes_pass_and_print_the_estimate(monkeypatch, capsys, tmp_path, name):
    env_runs(monkeypatch, tmp_path / "runs")
    assert main(["dem", "run", name, "--check", "--np", "1"]) == 0   # --np auto would follow the load
    out, err = capsys.readouterr()
    est = [l for l in out.splitlines() if "estimate:" in l]
    assert len(est) == 1 and "particles" in est[0] and "steps" in est[0] and "memory" in est[0] \
        and "wall time" in est[0], out
    assert not (tmp_path / "runs" / name).exists()
    if name == "paper":  # ~26 h on one rank at the measured rate: a warning, not a refusal
        assert "warning" in err and "would take" in err
    else:
        assert err == ""


def test_cost_warning(tmp_path, monkeypatch, capsys):
    """A long run passes with a warning naming its estimated wall time."""
    env_runs(monkeypatch, tmp_path / "runs")
    scene = tmp_path / "long.toml"
    scene.write_text(_edit(("shear_duration_s = 6.0", "shear_duration_s = 20000.0"),
                           ("dump_interval_s = 0.2", "dump_interval_s = 20.0"),
                           ("checkpoint_interval_s = 1.0", "checkpoint_interval_s = 100.0")))
    assert main(["dem", "run", str(scene), "--check", "--np", "1"]) == 0   # --np auto would follow the load
    out, err = capsys.readouterr()
    assert "would take ~" in err and " h on 1 rank" in err, err
