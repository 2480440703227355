# SPDX-License-Identifier: GPL-2.0-or-later
"""No scene value reaches the rendered LIGGGHTS input as anything but a validated number or one
of the allowed words (LIGGGHTS has a `shell` command): a newline and a command in every key of a
scene is refused, and a forged Scene whose words hold one cannot be rendered."""
from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from workflow.dem.deck import liquid_block, plan_chunks, render_chunk
from workflow.dem.scene import _ALIASES, DEFAULTS, load_scene, scene_from_dict
from workflow.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
TINY_TEXT = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
TINY = tomllib.loads(TINY_TEXT)
PAYLOAD = "1\nshell touch PWNED"
KEYS = [(sec, key) for sec, keys in DEFAULTS.items() for key in keys] + \
       [(sec, alias) for sec, aliases in _ALIASES.items() for alias in aliases]


def _with(sec: str, key: str, value) -> dict:
    raw = {s: dict(v) if isinstance(v, dict) else v for s, v in TINY.items()}
    section = raw.setdefault(sec, {})
    canon = _ALIASES.get(sec, {}).get(key, key)
    for k in list(section):  # drop the other spelling (_m / _dp) of the same key
        if _ALIASES.get(sec, {}).get(k, k) == canon:
            del section[k]
    section[key] = value
    return raw


@pytest.mark.parametrize("sec,key", KEYS, ids=[f"{s}.{k}" for s, k in KEYS])
def test_newline_and_command_in_every_key_is_refused(sec, key):
    with pytest.raises(UserError) as exc:
        scene_from_dict(_with(sec, key, PAYLOAD), name="tiny", source="inject.toml")
    assert f"{sec}.{key}" in str(exc.value) and "\n" not in str(exc.value).split(": ", 1)[0]


def test_newline_and_command_in_the_name_is_refused():
    with pytest.raises(UserError) as exc:
        scene_from_dict({**TINY, "name": "x" + PAYLOAD}, name="tiny", source="inject.toml")
    assert "scene name" in str(exc.value)


@pytest.mark.parametrize("field", ["model", "mode", "name"])
def test_cli_refuses_the_string_fields(tmp_path, field):
    """Through `dem run --check` (a file as a user would write it): exit 2, one line, no run."""
    esc = PAYLOAD.replace("\n", "\\n")
    if field == "name":
        text = f'name = "{esc}"\n' + TINY_TEXT
    else:
        old = 'model = "hooke"' if field == "model" else 'mode = "full"'
        assert old in TINY_TEXT
        text = TINY_TEXT.replace(old, f'{field} = "{esc}"')
    scene = tmp_path / "inject.toml"
    scene.write_text(text)
    runs = tmp_path / "runs"
    proc = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", str(scene), "--check"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "WETSHEAR_RUNS": str(runs)})
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and not runs.exists()


def _render_all(scene) -> str:
    run = Path("/nonexistent/runs") / scene.name
    return "\n".join(render_chunk(scene, c, run=run, restart_in=run / "in.restart" if c.index else None,
                                  restart_out=run / "out.restart", liquid_block=liquid_block(scene))
                     for c in plan_chunks(scene))


@pytest.mark.parametrize("name", ["tiny", "demo", "paper72", "paper"])
def test_rendered_decks_hold_no_shell(name):
    text = _render_all(load_scene(name))
    assert "shell" not in text and "$" not in text and "&" not in text


@pytest.mark.parametrize("field", ["name", "contact_model", "liquid_mode"])
def test_forged_scene_words_cannot_reach_the_deck(field):
    """Defence in depth: a Scene built around the validation still renders no command."""
    scene = dataclasses.replace(load_scene("tiny"), **{field: "full" + PAYLOAD})
    try:
        text = _render_all(scene)
    except UserError as exc:
        assert "LIGGGHTS input" in str(exc)
        return
    assert "shell" not in text
