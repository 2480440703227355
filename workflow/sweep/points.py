# SPDX-License-Identifier: GPL-2.0-or-later
"""The points of a one-at-a-time parameter sweep: ``--vary KEY=v1,v2`` -> scene files.

A sweep varies one scene key at a time around a base scene (docs/sensitivity.md).  KEY is a
scene key as docs/scenes.md spells it, ``section.key`` or the bare key where only one section
has it (``friction``, ``contact.friction``, ``max_bridge_volume_dp3``).  A value is a number,
a word (``size_distribution=uniform_radius``) or ``xF``: F times the base scene's value of that
key (``velocity_m_s=x0.5,x2``).  Every point is a complete scene, validated as `dem run` would
validate it before anything is written; a point whose scene equals the base (same digest)
is the base point and is run once.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from workflow.dem.scene import _ALIASES, DEFAULTS, Scene, load_scene, scene_from_dict, scene_path
from workflow.errors import UserError
from workflow.layout import NAME_MAX, NAME_PATTERN

#: the name of the base point's scene (and of its runs, base-sN)
BASE_POINT = "base"
#: keys that only mean something with another key set: varying radius_ratio makes the bed
#: uniform_radius, sigma_ln makes it lognormal (docs/scenes.md [particles])
IMPLIED = {("particles", "radius_ratio"): ("size_distribution", "uniform_radius"),
           ("particles", "sigma_ln"): ("size_distribution", "lognormal")}


@dataclass(frozen=True)
class Vary:
    """One ``--vary``: the scene key (section, canonical key, spelling) and its value tokens."""

    section: str
    key: str          # canonical (DEFAULTS) key
    spelling: str     # as given (a _dp / _dp3 alias or the canonical key)
    tokens: tuple[str, ...]

    @property
    def parameter(self) -> str:
        return f"{self.section}.{self.spelling}"


@dataclass(frozen=True)
class Point:
    """One scene of the sweep: ``parameter`` = ``value`` (None for the base point)."""

    name: str
    parameter: str | None
    value: float | str | None
    token: str | None
    base_value: float | str | None          # the base scene's value of ``parameter``
    raw: dict = field(repr=False, compare=False)
    scene: Scene = field(repr=False, compare=False)


def _spellings() -> dict[str, list[tuple[str, str]]]:
    """key as a file may spell it -> [(section, canonical key)]."""
    out: dict[str, list[tuple[str, str]]] = {}
    for sec, keys in DEFAULTS.items():
        for key in keys:
            out.setdefault(key, []).append((sec, key))
        for alias, canon in _ALIASES.get(sec, {}).items():
            out.setdefault(alias, []).append((sec, canon))
    return out


def resolve_key(text: str) -> tuple[str, str, str]:
    """``section.key`` or a bare key -> (section, canonical key, spelling); UserError otherwise."""
    spellings = _spellings()
    if "." in text:
        sec, _, key = text.partition(".")
        hits = [(s, c) for s, c in spellings.get(key, []) if s == sec]
    else:
        key = text
        hits = spellings.get(key, [])
    if not hits:
        close = sorted(k for k in spellings if k.split("_")[0] == key.split("_")[0])[:6]
        hint = f" (did you mean: {', '.join(close)}?)" if close else ""
        raise UserError(f"--vary {text}: not a scene key{hint}; the keys are listed in docs/scenes.md")
    if len(hits) > 1:
        raise UserError(f"--vary {text}: the key is in several sections ({', '.join(s for s, _ in hits)}); "
                        "write section.key")
    sec, canon = hits[0]
    if sec == "run" and canon == "seed":
        raise UserError("--vary run.seed: seeds are given with --seeds, not varied as a parameter")
    if sec == "time":
        raise UserError(f"--vary {text}: [time] keys set the run's length and output, not the material; "
                        "use --shear-s for the shear length")
    return sec, canon, key


def parse_vary(text: str) -> Vary:
    """``KEY=v1,v2,...`` -> Vary (the values are checked when the points are made)."""
    key, sep, values = text.partition("=")
    if not sep or not key:
        raise UserError(f"--vary {text!r}: expected KEY=v1,v2,... (e.g. friction=0.1,1.0)")
    tokens = tuple(t.strip() for t in values.split(","))
    if not values.strip() or any(not t for t in tokens):
        raise UserError(f"--vary {text!r}: empty value list or empty value; give KEY=v1,v2,...")
    if len(set(tokens)) != len(tokens):
        raise UserError(f"--vary {text!r}: a value is given twice")
    sec, canon, spelling = resolve_key(key.strip())
    return Vary(sec, canon, spelling, tokens)


def _value(vary: Vary, token: str, base: Scene, base_raw: dict):
    """The value a token stands for: a number, a word, or xF times the base value."""
    if token.startswith("x") and _is_number(token[1:]):
        factor = float(token[1:])
        base_value = _base_value(vary, base, base_raw)
        if not isinstance(base_value, (int, float)) or isinstance(base_value, bool):
            raise UserError(f"--vary {vary.parameter}={token}: the base value {base_value!r} is not a number")
        return float(base_value) * factor
    if _is_number(token):
        x = float(token)
        if not math.isfinite(x):
            raise UserError(f"--vary {vary.parameter}={token}: not a finite number")
        return int(x) if re.fullmatch(r"[+-]?\d+", token) else x
    if token in ("true", "false"):
        return token == "true"
    return token


def _base_value(vary: Vary, base: Scene, base_raw: dict):
    """The base scene's value of the key in the spelling given (raw file entry, else the Scene)."""
    entry = base_raw.get(vary.section, {})
    if vary.spelling in entry:
        return entry[vary.spelling]
    scene_key = {"velocity_m_s": "shear_velocity_m_s", "model": "contact_model", "mode": "liquid_mode"}.get(
        vary.key, vary.key)
    value = getattr(base, scene_key, None)
    if vary.spelling != vary.key and isinstance(value, float):  # a _dp / _dp3 alias
        power = 3 if vary.spelling.endswith("_dp3") else 1
        value = value / base.diameter_m**power
    return value


#: the value a key "has" in a scene that does not use it: a monodisperse bed is radius_ratio 1
#: (uniform_radius) and sigma_ln 0 (lognormal)
UNUSED_VALUE = {("particles", "radius_ratio"): 1.0, ("particles", "sigma_ln"): 0.0}


def base_value_of(vary: Vary, base: Scene, base_raw: dict):
    """The base scene's value of the varied key (the sweep's series start there)."""
    value = _base_value(vary, base, base_raw)
    if value is None:
        value = UNUSED_VALUE.get((vary.section, vary.key))
    return value


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _point_name(vary: Vary, token: str) -> str:
    """friction-0.01, velocity_m_s-x0.5: the key as spelt, then the token (as a run name)."""
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", token)
    return f"{vary.spelling}-{safe}"


def base_raw(base: str, shear_s: float | None) -> tuple[dict, Scene]:
    """The base scene's tables, with the shear length set, and its Scene."""
    path = scene_path(base)
    load_scene(base)                         # the base's own checks, with its own messages
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    raw = {sec: dict(v) if isinstance(v, dict) else v for sec, v in raw.items()}
    raw["name"] = BASE_POINT
    if shear_s is not None:
        if not (math.isfinite(shear_s) and shear_s > 0):
            raise UserError(f"--shear-s {shear_s!r}: must be a positive number of seconds")
        raw.setdefault("time", {})["shear_duration_s"] = float(shear_s)
    return raw, scene_from_dict(raw, name=BASE_POINT, source=f"{path} (base of the sweep)")


#: keys that change nothing on some beds (docs/scenes.md [liquid]): a sweep over one of them there
#: would run the same DEM twice under two names; key -> (the bed it needs, the test on the point's Scene)
NEEDS = {("liquid", "initial_film"): ("a polydisperse bed (particles.size_distribution uniform_radius or "
                                      "lognormal)", lambda scene: scene.polydisperse)}


def make_points(base: str, varies: list[Vary], shear_s: float | None) -> list[Point]:
    """The base point, then one point per value of each --vary (scene-checked, de-duplicated).

    A value that gives the base scene is the base point: its name, its tables and its Scene are
    the base's (its own tables would name the run after the value and it would run under another
    name than the one it is looked for).  Refused: a --vary all of whose values give the base scene
    (it varies nothing), two values whose point names are the same (a run name holds only
    [A-Za-z0-9_.-]: other characters become "_"), and a key the point's bed does not use (NEEDS)."""
    if not varies:
        raise UserError("give at least one --vary KEY=v1,v2,...")
    params = [v.parameter for v in varies]
    if len(set((v.section, v.key) for v in varies)) != len(varies):
        raise UserError(f"--vary: a key is given twice ({', '.join(params)}); list all its values in one --vary")
    raw0, scene0 = base_raw(base, shear_s)
    points = [Point(BASE_POINT, None, None, None, None, raw0, scene0)]
    by_digest = {scene0.digest(): points[0]}
    by_name: dict[str, str] = {}               # point name -> the --vary value that made it
    for vary in varies:
        own = 0                                # points of this --vary that are not the base
        for token in vary.tokens:
            value = _value(vary, token, scene0, raw0)
            raw = {sec: dict(v) if isinstance(v, dict) else v for sec, v in raw0.items()}
            table = raw.setdefault(vary.section, {})
            for spelling in [vary.key, *[a for a, c in _ALIASES.get(vary.section, {}).items() if c == vary.key]]:
                table.pop(spelling, None)    # one spelling of the key only
            table[vary.spelling] = value
            if (vary.section, vary.key) in IMPLIED:
                key, word = IMPLIED[(vary.section, vary.key)]
                table[key] = word
            name = _point_name(vary, token)
            if not NAME_PATTERN.fullmatch(name) or len(name) > NAME_MAX - 8:
                raise UserError(f"--vary {vary.parameter}={token}: the point name {name[:40]!r} is not a usable "
                                "run name; shorten the value")
            raw["name"] = name
            scene = scene_from_dict(raw, name=name, source=f"--vary {vary.parameter}={token}")
            need = NEEDS.get((vary.section, vary.key))
            if need is not None and not need[1](scene):
                raise UserError(f"--vary {vary.parameter}={token}: {vary.key} changes nothing on the point's "
                                f"bed (particles.size_distribution = {scene.size_distribution}); it needs "
                                f"{need[0]}: vary it around a base scene with such a bed")
            same = by_digest.get(scene.digest())
            if same is not None and same.name != BASE_POINT:
                raise UserError(f"--vary {vary.parameter}={token}: gives the same scene as point {same.name}")
            if same is not None:             # the base scene: the base point, under the base's name and tables
                points.append(Point(BASE_POINT, vary.parameter, value, token, base_value_of(vary, scene0, raw0),
                                    raw0, scene0))
                continue
            if name in by_name:
                raise UserError(f"--vary {vary.parameter}={token}: its point name {name} is the name of "
                                f"{vary.parameter}={by_name[name]} (a run name keeps only A-Z, a-z, 0-9, _ . -); "
                                "write the values in ASCII digits and letters")
            by_name[name] = token
            point = Point(name, vary.parameter, value, token, base_value_of(vary, scene0, raw0), raw, scene)
            by_digest[scene.digest()] = point
            points.append(point)
            own += 1
        if not own:
            raise UserError(f"--vary {vary.parameter}={','.join(vary.tokens)}: every value gives the base scene "
                            f"({vary.key} = {base_value_of(vary, scene0, raw0)!r} in {base}): the sweep would vary "
                            "nothing; give other values")
    return points


def toml_text(raw: dict, header: str = "") -> str:
    """A scene's tables as TOML (flat tables of scalars: all a scene file holds)."""
    lines = [f"# {line}" for line in header.splitlines()]
    if "name" in raw:
        lines.append(f"name = {_toml_scalar(raw['name'])}")
    for sec, table in raw.items():
        if sec == "name":
            continue
        lines += ["", f"[{sec}]"]
        lines += [f"{k} = {_toml_scalar(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _toml_scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise UserError(f"scene value {v!r}: not a TOML scalar a scene can hold")


def scene_file(sweep_dir: Path, point: Point) -> Path:
    """sweep_dir/scenes/NAME.toml."""
    return Path(sweep_dir) / "scenes" / f"{point.name}.toml"
