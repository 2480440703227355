# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear dem export` / `dem adopt`: one plain LIGGGHTS deck per scene (workflow/dem/export.py).

The exported tiny deck, run by plain mpirun (no wetshear), writes dumps byte-identical to the
runner's (session fixture `tiny_run`, 1 rank), and the folder it ran in, adopted as a run, is
taken by `wetshear cg`.  The shipped decks (dem_inputs/decks/) are what export writes today.
"""
from __future__ import annotations

import filecmp
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from workflow.dem.deck import plan_chunks
from workflow.dem.export import DECK_NAME, deck_files, deck_text
from workflow.dem.scene import load_scene

ROOT = Path(__file__).resolve().parents[2]
WS = [sys.executable, "-m", "workflow.cli"]
SCENES = sorted(p.stem for p in (ROOT / "dem_inputs" / "scenes").glob("*.toml"))
DECKS = ROOT / "dem_inputs" / "decks"
#: LIGGGHTS commands whose last word(s) name a file the deck reads or writes
_FILE_COMMANDS = re.compile(r"^(include|read_restart|write_restart|write_dump .*|dump +\S+ +\S+ +\S+ +\S+|"
                            r"shell +(mkdir|rm))\s+(.*)$")


def ws(args, runs, check=True):
    r = subprocess.run(WS + list(map(str, args)), cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "WETSHEAR_RUNS": str(runs)})
    if check:
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r


@pytest.mark.parametrize("scene", SCENES)
def test_shipped_deck_is_up_to_date(scene):
    """dem_inputs/decks/SCENE/ holds exactly what `wetshear dem export SCENE` writes (`make decks`)."""
    want = deck_files(load_scene(scene))
    folder = DECKS / scene
    assert folder.is_dir(), f"{folder} missing: run `make decks`"
    assert sorted(p.name for p in folder.iterdir()) == sorted(want), "run `make decks`"
    for name, text in want.items():
        assert (folder / name).read_text() == text, f"{folder / name} is out of date: run `make decks`"


def test_no_deck_of_a_scene_that_is_gone():
    assert sorted(p.name for p in DECKS.iterdir()) == SCENES, \
        "dem_inputs/decks/ and the scenes differ: `make decks` writes the missing decks; delete those of removed scenes"


def test_deck_is_self_contained_and_holds_every_chunk():
    """Relative paths inside the folder only; each chunk once, in order, with its checkpoint."""
    s = load_scene("tiny")
    text = deck_text(s)
    chunks = plan_chunks(s)
    for line in text.splitlines():
        m = _FILE_COMMANDS.match(line)
        if not m:
            continue
        for word in m.group(3).split():
            assert not word.startswith("/") and ".." not in word.split("/"), line
    assert "/" + "tmp" not in text and str(ROOT) not in text
    labels = re.findall(r"^label +chunk_(\d+)$", text, re.M)
    assert labels == [str(c.index) for c in chunks]
    assert text.count("\nclear\n") == len(chunks) - 1
    writes = re.findall(r"^write_restart +(\S+)$", text, re.M)
    reads = re.findall(r"^read_restart +(\S+)$", text, re.M)
    assert writes == [f"restarts/chunk.{c.index:03d}.restart" for c in chunks]
    assert reads == writes[:-1]                       # chunk k starts from chunk k-1's checkpoint
    # the films are computed inside LIGGGHTS once, at the start of the shear; no Python value
    assert text.count("variable        wsfilm equal") == 1 and "set             group free property/atom " \
        "liquidFilmVolume v_wsfilma" in text
    assert "dumps/burst/atoms.*.txt" in text and "dumps/atoms.*.txt" in text


def test_export_refuses_to_overwrite_and_names_the_command(tmp_path):
    out = tmp_path / "deck"
    r = ws(["dem", "export", "tiny", "--out", out, "--np", "2"], tmp_path / "runs")
    assert "mpirun -np 2 --bind-to none -x LD_PRELOAD=$WETSHEAR_PLUGIN liggghts -in in.split_bottom" in r.stdout
    assert "mpirun -np 2 --bind-to none -x LD_PRELOAD=$WETSHEAR_PLUGIN liggghts -in in.split_bottom" in \
        (out / "README.md").read_text()
    r = ws(["dem", "export", "tiny", "--out", out], tmp_path / "runs", check=False)
    assert r.returncode == 2 and "--force" in r.stderr and len(r.stderr.splitlines()) == 1
    r = ws(["dem", "export", "tiny", "--out", out, "--seed", "3", "--force"], tmp_path / "runs")
    rec = json.loads((out / "deck.json").read_text())
    assert rec["scene"] == "tiny-s3" and rec["scene_values"]["seed"] == 3


def test_adopt_refuses_an_edited_or_unfinished_deck(tmp_path):
    runs = tmp_path / "runs"
    out = tmp_path / "deck"
    ws(["dem", "export", "tiny", "--out", out], runs)
    r = ws(["dem", "adopt", out, "t"], runs, check=False)           # never ran: no log
    assert r.returncode == 2 and "log.liggghts: missing" in r.stderr and len(r.stderr.splitlines()) == 1
    (out / "log.liggghts").write_text("Step Atoms KinEng\n" + "0 888 0 0 0 0 0 0 0\n" + "2885 888 0 0 0 0 0 0 0\n")
    r = ws(["dem", "adopt", out, "t"], runs, check=False)
    assert r.returncode == 2 and "the deck has not finished" in r.stderr
    deck = out / DECK_NAME
    deck.write_text(deck.read_text().replace("run             2885", "run             2886", 1))
    r = ws(["dem", "adopt", out, "t"], runs, check=False)
    assert r.returncode == 2 and "differs from the exported file" in r.stderr
    assert not (runs / "t").exists()


def test_adopt_refuses_a_deck_edited_with_its_hash_recomputed(tmp_path):
    """The friction changed in the deck and deck.json's SHA-256 recomputed: the deck is not its
    scene any more, and adopting it would record the scene's friction for the deck's run."""
    import hashlib
    runs = tmp_path / "runs"
    out = tmp_path / "deck"
    ws(["dem", "export", "tiny", "--out", out], runs)
    deck = out / DECK_NAME
    text = deck.read_text()
    mu = " ".join(["0.5"] * 9)
    assert f"coefficientFriction peratomtypepair 3 {mu}" in text
    text = text.replace(f"coefficientFriction peratomtypepair 3 {mu}",
                        "coefficientFriction peratomtypepair 3 " + " ".join(["0.01"] * 9))
    deck.write_text(text)
    rec = json.loads((out / "deck.json").read_text())
    rec["deck_sha256"] = hashlib.sha256(text.encode()).hexdigest()
    (out / "deck.json").write_text(json.dumps(rec))
    (out / "log.liggghts").write_text("Step Atoms KinEng\n0 888 0 0 0 0 0 0 0\n")
    r = ws(["dem", "adopt", out, "t"], runs, check=False)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert "its physics differ from the scene" in r.stderr and "0.01" in r.stderr
    assert not (runs / "t").exists()


@pytest.mark.dem
@pytest.mark.slow
def test_exported_tiny_deck_reproduces_the_runner_and_is_adopted(tiny_run, tmp_path, plugin_lib):
    """Plain `mpirun -np 1 liggghts -in in.split_bottom` (as the README says) = `wetshear dem run tiny
    --np 1`, byte for byte in every dump; the adopted folder's run.json is the runner's."""
    runs = tmp_path / "runs"
    out = tmp_path / "deck"
    ws(["dem", "export", "tiny", "--out", out], runs)
    env = {**os.environ, "WETSHEAR_PLUGIN": str(plugin_lib)}
    cmd = ["mpirun", "-np", "1", "--bind-to", "none", "-x", f"LD_PRELOAD={plugin_lib}", "liggghts", "-in", DECK_NAME]
    p = subprocess.run(cmd, cwd=out, env=env, capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    mine = tiny_run / "dem" / "dumps"
    names = sorted(str(q.relative_to(mine)) for q in mine.rglob("*.txt"))
    assert len(names) > 20 and any(n.startswith("burst/") for n in names)
    assert sorted(str(q.relative_to(out / "dumps")) for q in (out / "dumps").rglob("*.txt")) == names
    differ = [n for n in names if not filecmp.cmp(mine / n, out / "dumps" / n, shallow=False)]
    assert not differ, f"{len(differ)} of {len(names)} dumps differ, first {differ[0]}"
    assert filecmp.cmp(tiny_run / "dem" / "settled.txt", out / "settled.txt", shallow=False)
    assert sorted(q.name for q in (out / "restarts").iterdir()) == ["chunk.007.restart", "chunk.008.restart"]

    ws(["dem", "adopt", out, "tiny_deck"], runs)
    a = json.loads((runs / "tiny_deck" / "dem" / "run.json").read_text())
    b = json.loads((tiny_run / "dem" / "run.json").read_text())
    assert {k for k in a if a[k] != b.get(k)} <= {"scene", "scene_file"} and a["scene"] == "tiny_deck"
    assert b["scene_file"].endswith(a["scene_file"]) and a["scene_file"] == "dem_inputs/scenes/tiny.toml"
    assert (runs / "tiny_deck" / "dem" / "thermo.txt").read_text() == (tiny_run / "dem" / "thermo.txt").read_text()
    done = json.loads((runs / "tiny_deck" / "dem" / "complete.json").read_text())
    ref = json.loads((tiny_run / "dem" / "complete.json").read_text())
    for k in ("atoms", "steps", "n_free", "chunks", "liquid_reference_m3", "liquid_drift_max_rel", "ranks"):
        assert done[k] == ref[k], k
    r = ws(["cg", "tiny_deck", "--no-progress"], runs)                  # the pipeline takes it
    assert (runs / "tiny_deck" / "cg" / "fields.h5").stat().st_size > 10_000, r.stdout


@pytest.mark.parametrize("where", ["../secret.txt", "/etc/hostname", "link.liggghts"])
def test_adopt_takes_only_the_deck_folders_own_files(tmp_path, where):
    """deck.json naming a file outside the folder (with its SHA-256 recomputed) or a symlink out of
    it is refused in one line before anything is written: no copy, no hard link outward."""
    import hashlib

    runs = tmp_path / "runs"
    out = tmp_path / "deck"
    ws(["dem", "export", "tiny", "--out", out], runs)
    (tmp_path / "secret.txt").write_text("create_atoms 1 single 0 0 0\n")
    target = tmp_path / "secret.txt" if where != "/etc/hostname" else Path(where)
    if where == "link.liggghts":
        (out / where).symlink_to(target)
    rec = json.loads((out / "deck.json").read_text())
    rec["glued_file"] = where
    rec["glued_sha256"] = hashlib.sha256(target.read_text().encode()).hexdigest()
    (out / "deck.json").write_text(json.dumps(rec))
    r = ws(["dem", "adopt", out, "t"], runs, check=False)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert ("outside the deck folder" in r.stderr) or ("not a regular file" in r.stderr), r.stderr
    assert not (runs / "t").exists()
