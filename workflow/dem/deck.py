# SPDX-License-Identifier: GPL-2.0-or-later
"""Render a `Scene` into LIGGGHTS input files (templates in dem_inputs/templates).

A run is a sequence of chunks, each one LIGGGHTS process: chunk 0 builds the cell and inserts
the particles, every later chunk starts from the restart file the previous chunk wrote.  An
uninterrupted run and a run resumed after a kill therefore execute the very same processes and
end in the same state.  Stages: fill (insertion + fall), settle, shear (walls move); the films
are set at the start of the first shear chunk from the settled bed, computed inside LIGGGHTS
(template films.liggghts, `films_values`): the runner and the exported one-file deck
(workflow/dem/export.py) then set the very same bits.

Coordinates: x across the slit (x = 0), free cell |x| < L/2; y periodic in [0, L_y); z up with
the top of the (mean) glued bottom layer at z = 0.  Glued particles: type 2 (x < 0, moves at
-V/2 in y) and type 3 (x > 0, +V/2); free particles type 1.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.layout import templates_dir
from workflow.dem.scene import Scene
from workflow.errors import UserError

INSERT_VOLUME_FRACTION = 0.25  # of the insertion region (random sequential insertion)
FREE_TYPE, LEFT_TYPE, RIGHT_TYPE = 1, 2, 3
ATOM_COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "mass",
                "f_liquidFilmVolume", "f_liquidBridgeShare"]
BRIDGE_COLUMNS = ["xi", "yi", "zi", "xj", "yj", "zj", "id_i", "id_j", "periodic", "bridge_volume"]
THERMO_COLUMNS = ["step", "atoms", "ke", "film_total", "bridge_share_total", "liquid_total",
                  "film_min", "bridge_share_min", "lost_total"]


@dataclass(frozen=True)
class Chunk:
    """One LIGGGHTS process: steps (step0, step1] of one stage."""

    index: int
    stage: str          # "fill" | "settle" | "shear" | "burst" (shear with dense dumps)
    step0: int
    step1: int
    first_of_stage: bool
    last_of_stage: bool

    @property
    def nsteps(self) -> int:
        return self.step1 - self.step0


def plan_chunks(scene: Scene) -> list[Chunk]:
    """Split fill / settle / shear into checkpoint-sized chunks (multiples of the dump interval)."""
    chunks: list[Chunk] = []
    step = 0
    for stage, secs in (("fill", scene.fill_duration_s), ("settle", scene.settle_duration_s),
                        ("shear", scene.shear_duration_s)):
        n = scene.stage_steps(secs)
        end = step + n
        _append_stage(chunks, stage, step, end, scene.checkpoint_steps)
        step = end
    if scene.burst_steps:
        _append_stage(chunks, "burst", step, step + scene.burst_steps, scene.checkpoint_steps)
    return chunks


def _append_stage(chunks: list[Chunk], stage: str, step: int, end: int, length: int) -> None:
    first = True
    while step < end:
        nxt = min(step + length, end)
        chunks.append(Chunk(len(chunks), stage, step, nxt, first, nxt == end))
        first = False
        step = nxt


def stage_bounds(chunks: list[Chunk]) -> dict[str, tuple[int, int]]:
    out: dict[str, tuple[int, int]] = {}
    for c in chunks:
        lo, hi = out.get(c.stage, (c.step0, c.step1))
        out[c.stage] = (min(lo, c.step0), max(hi, c.step1))
    return out


# ---- geometry ----------------------------------------------------------------------------
def glued_positions(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Centres [m] (n, 3) and types of the glued particles of both L-shaped halves.

    Square lattices of spacing >= d_p: the bottom plate (centres at z = -d_p/2) and the side
    walls (centres at x = -+(L/2 + d_p/2), up to H + side_wall_extra_height_dp d_p).  Each glued
    particle is shifted along the wall normal by a seeded uniform random amount of total
    width wall_roughness_dp d_p, so the walls are rough and do not impose a crystal.
    """
    d = scene.diameter_m
    L, Ly, H = scene.width_m, scene.periodic_length_m, scene.fill_height_m
    rng = np.random.default_rng(scene.seed)
    amp = scene.wall_roughness_dp * d
    nx, ny, nz = (int(n) for n in _glued_lattice(scene))
    y = (np.arange(ny) + 0.5) * (Ly / ny)
    xs = (np.arange(nx) + 0.5) * (0.5 * L / nx)
    zs = -0.5 * d + np.arange(1, nz + 1) * d       # side column above the bottom row
    pos, typ = [], []
    for sign, t in ((-1.0, LEFT_TYPE), (1.0, RIGHT_TYPE)):
        bx, by = np.meshgrid(xs, y, indexing="ij")
        bottom = np.column_stack([sign * bx.ravel(), by.ravel(), np.full(bx.size, -0.5 * d)])
        # the corner column and the side wall
        cx = np.concatenate([[-0.5 * d], zs])
        sz, sy = np.meshgrid(cx, y, indexing="ij")
        side = np.column_stack([np.full(sz.size, sign * (0.5 * L + 0.5 * d)), sy.ravel(), sz.ravel()])
        bottom[:, 2] += rng.uniform(-0.5, 0.5, len(bottom)) * amp
        side[:, 0] += sign * rng.uniform(-0.5, 0.5, len(side)) * amp
        pos += [bottom, side]
        typ += [np.full(len(bottom), t), np.full(len(side), t)]
    return np.concatenate(pos), np.concatenate(typ)


def _glued_lattice(scene: Scene) -> tuple[float, float, float]:
    """Lattice sites of one half (floats, so that an absurd cell gives a large number, not an
    overflow): nx bottom sites across, ny along y, nz side sites above the bottom row."""
    d = scene.diameter_m
    top = scene.fill_height_m + scene.side_wall_extra_height_dp * d
    return (max(1.0, float(np.floor(0.5 * scene.width_m / d + 1e-9))),
            max(1.0, float(np.floor(scene.periodic_length_m / d + 1e-9))),
            max(1.0, float(np.ceil((top + 0.5 * d) / d))))


def glued_count(scene: Scene) -> float:
    """Number of glued particles ``glued_positions`` makes, without making them (a float)."""
    nx, ny, nz = _glued_lattice(scene)
    return 2.0 * ny * (nx + nz + 1.0)


def box_bounds(scene: Scene) -> dict[str, float]:
    """Simulation box, safety planes and insertion region [m]."""
    d = scene.diameter_m
    L, Ly, H = scene.width_m, scene.periodic_length_m, scene.fill_height_m
    amp = scene.wall_roughness_dp * d
    ins_h = scene.n_free * scene.particle_volume_m3 / (INSERT_VOLUME_FRACTION * L * Ly)
    ins_zlo = 0.5 * d + 0.5 * amp
    ins_zhi = ins_zlo + max(ins_h, 2.0 * d)
    safe = d + 0.5 * amp + 0.05 * d
    return {
        "xlo": -0.5 * L - safe - d, "xhi": 0.5 * L + safe + d,
        "zlo": -safe - d, "zhi": ins_zhi + 2.0 * d,
        "safe_z": -safe, "safe_xlo": -0.5 * L - safe, "safe_xhi": 0.5 * L + safe,
        "ins_xlo": -0.5 * L + 0.5 * amp, "ins_xhi": 0.5 * L - 0.5 * amp,
        "ins_zlo": ins_zlo, "ins_zhi": ins_zhi,
    }


#: the thermo header of the `run 0` of films.liggghts; the row after it holds step, film, H_bed, n_free, sum r^2
FILMS_HEADER = ["Step", "wsfilm", "wshbed", "wsnfree", "wsr2sum"]


def films_values(scene: Scene) -> dict[str, object]:
    """Placeholders of films.liggghts: the film per free particle is computed by LIGGGHTS as
    fixed_film + q0 L L_y H_bed / n_free, H_bed = 2 <z_i> over the free particles.

    Q0 := total liquid / (L L_y H_bed); for a bed of uniform density from the plate top z = 0 to
    H_bed the mean centre height is H_bed / 2.  <z_i> is the free particles' centre of mass
    (`xcm(free,z)`: the centre of their solid volume, as they have one density).  A polydisperse bed
    shares the liquid by each particle's volume or surface (film_weight, docs/scenes.md).  A scene gives either the liquid content (q0; then
    fixed_film = 0) or the film itself (fixed_film; then q0 = 0): adding an exact zero keeps the
    value bit for bit.  Computed in LIGGGHTS, not in Python from settled.txt: that file holds 6
    significant digits, so a Python value differs from LIGGGHTS' in the 7th digit and the
    exported deck (which has no Python) could not set the same films (docs/scenes.md).
    """
    fixed = scene.film_volume_per_particle_m3
    return {"film_weight": scene.initial_film if scene.polydisperse else "uniform",
            "fixed_film": float(fixed) if fixed is not None else 0.0,
            "q0": 0.0 if fixed is not None else float(scene.liquid_content_m3_m3),
            "L": scene.width_m, "Ly": scene.periodic_length_m}


class FilmsReader:
    """Reads LIGGGHTS' output line by line; ``feed`` returns {"film_volume_m3", "H_bed_m",
    "n_free"} at the row after films.liggghts' thermo header (FILMS_HEADER), else None."""

    def __init__(self):
        self._armed = False

    def feed(self, line: str) -> dict | None:
        words = line.split()
        if words == FILMS_HEADER:
            self._armed = True
            return None
        if not self._armed or len(words) != len(FILMS_HEADER):
            return None
        self._armed = False
        try:
            return {"film_volume_m3": float(words[1]), "H_bed_m": float(words[2]),
                    "n_free": int(float(words[3]))}
        except ValueError:
            return None


def films_record(scene: Scene, films: dict) -> tuple[float, float, float]:
    """Film per free particle [m^3], Q0 and H_bed [m] of the films LIGGGHTS set (parse_films_line)."""
    film, h_bed, n = films["film_volume_m3"], films["H_bed_m"], films["n_free"]
    if scene.film_volume_per_particle_m3 is not None:
        return film, film * n / (scene.width_m * scene.periodic_length_m * h_bed), h_bed
    return film, scene.liquid_content_m3_m3, h_bed


# ---- rendering ---------------------------------------------------------------------------
_PLACEHOLDER = re.compile(r"@([A-Za-z0-9_]+)@")
#: what a placeholder may become besides a number: words, numbers and paths separated by spaces.
#: No newline, '&' (line continuation), '#', '$' (variables), quotes or ';': a scene value can
#: never add a LIGGGHTS command (LIGGGHTS has `shell`).  The scene itself admits only numbers and
#: the words of CONTACT_MODELS / LIQUID_MODES, and a name of workflow.layout.NAME_PATTERN.
_SAFE_TEXT = re.compile(r"[A-Za-z0-9_./+\- ]*")


def render_template(name: str, values: dict[str, object]) -> str:
    """Fill @key@ placeholders of dem_inputs/templates/NAME.liggghts; every key must be given."""
    text = (templates_dir() / f"{name}.liggghts").read_text()

    def sub(m):
        key = m.group(1)
        if key not in values:
            raise KeyError(f"template {name}.liggghts: no value for @{key}@")
        v = values[key]
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return repr(v) if isinstance(v, float) else str(v)
        out = str(v)
        if not _SAFE_TEXT.fullmatch(out):
            raise UserError(f"template {name}.liggghts: @{key}@ = {out!r} holds characters a LIGGGHTS input "
                            "must not get from a scene or a path (only letters, digits, '_', '.', '/', '+', '-', "
                            "spaces)")
        return out

    return _PLACEHOLDER.sub(sub, text)


def _pairs(value: float, n: int = 3) -> str:
    return " ".join([f"{value:.17g}"] * (n * n))


def _per_type(value: float, n: int = 3) -> str:
    return " ".join([f"{value:.17g}"] * n)


def model_values(scene: Scene) -> dict[str, object]:
    """Placeholder values shared by all chunks."""
    d = scene.diameter_m
    normal = "hooke/stiffness" if scene.contact_model == "hooke" else "hertz"
    kn = scene.normal_stiffness_N_m
    vals: dict[str, object] = {
        "scene": scene.name, "d_p": d, "r_p": scene.radius_m, "density": scene.density_kg_m3,
        "Ly": scene.periodic_length_m, "dt": scene.timestep_s, "g": scene.gravity_m_s2,
        "normal": normal, "skin": 0.25 * d,
        # a scene run stops at the first wet pair lost from the neighbour list (docs/plugin.md)
        "cohesion": "" if scene.liquid_mode == "off" else "cohesion liquid/migration stopOnLostLiquid on",
        "kn9": _pairs(kn), "kt9": _pairs(kn * scene.tangential_stiffness_ratio),
        "gn9": _pairs(scene.gamman_per_s), "gt9": _pairs(0.0),
        "mu9": _pairs(scene.friction), "E3": _per_type(scene.youngs_modulus_Pa),
        "nu3": _per_type(scene.poisson_ratio), "e9": _pairs(scene.restitution),
        "thermo_steps": scene.thermo_steps, "dump_steps": scene.dump_steps,
        "n_free": scene.n_free,
        "seed2": _prime_seed(scene.seed, 2), "seed3": _prime_seed(scene.seed, 3),
        "vminus": -0.5 * scene.shear_velocity_m_s, "vplus": 0.5 * scene.shear_velocity_m_s,
        "free_type": FREE_TYPE, "left_type": LEFT_TYPE, "right_type": RIGHT_TYPE,
    }
    vals.update(box_bounds(scene))
    return vals


def particle_templates(scene: Scene) -> list[dict[str, object]]:
    """Placeholders of particle_template.liggghts, one per radius class (Scene.size_classes):
    template k, its seed and radius.  Template 1 has the seed a monodisperse deck always had;
    the others' seeds lie in a range of their own (TEMPLATE_SEED_BASE), not in another seed's."""
    out = []
    for k, (radius, _) in enumerate(scene.size_classes(), start=1):
        seed = _prime_seed(scene.seed, 1) if k == 1 else _prime_seed(scene.seed, k, base=TEMPLATE_SEED_BASE)
        out.append({"k": k, "seed": seed, "radius": float(radius)})
    return out


def distribution_values(scene: Scene) -> dict[str, object]:
    """Placeholders of fill.liggghts' particle distribution: one template (mass-based, as a
    monodisperse deck always had) or equal number weights (docs/scenes.md [particles])."""
    classes = scene.size_classes()
    weights = " ".join(f"pts{k} {w!r}" for k, (_, w) in enumerate(classes, start=1))
    style = "particledistribution/discrete/numberbased" if scene.polydisperse else "particledistribution/discrete"
    return {"distribution": style, "n_templates": len(classes), "template_weights": weights}


#: the seeds of particle templates 2, 3, ...: a range no run's insertion seeds (_prime_seed) reach
TEMPLATE_SEED_BASE = 200_000_003


def _prime_seed(seed: int, k: int, base: int = 10007) -> int:
    """LIGGGHTS insertion seeds must be primes > 10000: the first prime from base + 1000 seed + 97 k
    that lies above seed k-1's (so the k streams of one run differ: a prime gap of more than 97
    made two of them equal for 228 of the seeds below 100000).  Seeds are at most MAX_SEED
    (scene.py), so no two runs' seeds share a stream."""
    n = base + 1000 * (seed % 100000) + 97 * k
    if k > 1:
        n = max(n, _prime_seed(seed, k - 1, base) + 1)
    while not _is_prime(n):
        n += 1
    return n


def _is_prime(n: int) -> bool:
    if n < 2 or n % 2 == 0:
        return n == 2
    f = 3
    while f * f <= n:
        if n % f == 0:
            return False
        f += 2
    return True


def liquid_block(scene: Scene) -> str:
    """Plugin settings; mode "passive" = bridges and migration with surface tension 0 (no force)."""
    if scene.liquid_mode == "off":
        return ""
    gamma = scene.surface_tension_N_m if scene.liquid_mode == "full" else 0.0
    return render_template("liquid_migration", {
        "liquid_mode": scene.liquid_mode, "surface_tension": float(gamma),
        "theta3": _per_type(scene.contact_angle_deg), "vmax": scene.max_bridge_volume_m3,
        "vmin": scene.min_bridge_volume_m3, "chi": scene.distribution_coefficient})


def glued_file_text(scene: Scene) -> str:
    pos, typ = glued_positions(scene)
    lines = [f"# {len(pos)} glued wall particles (type {LEFT_TYPE}: x < 0, type {RIGHT_TYPE}: x > 0)"]
    lines += [f"create_atoms {t} single {x:.17g} {y:.17g} {z:.17g} units box"
              for (x, y, z), t in zip(pos, typ)]
    return "\n".join(lines) + "\n"


def chunk_paths(run: Path) -> dict[str, Path]:
    """The files a chunk of the run in ``run`` names (the layout's paths under it)."""
    return {"glued_file": layout.glued_file(run), "dumps_dir": layout.dumps_dir(run),
            "burst_dir": layout.burst_dumps_dir(run), "settled_file": layout.settled_file(run)}


def render_chunk(scene: Scene, chunk: Chunk, *, run: Path | None = None, restart_in: Path | None,
                 restart_out: Path, liquid_block: str = "", paths: dict[str, Path] | None = None) -> str:
    """The complete LIGGGHTS input of one chunk of the run in ``run`` (give it absolute: the
    input names its files by the layout's paths under it), or with ``paths`` (chunk_paths'
    keys) instead, e.g. relative ones for the exported deck (workflow/dem/export.py)."""
    paths = chunk_paths(run) if paths is None else paths
    vals = model_values(scene)
    vals.update(chunk=chunk.index, stage=chunk.stage, step0=chunk.step0, step1=chunk.step1,
                nsteps=chunk.nsteps, glued_file=paths["glued_file"],
                restart_in=restart_in, restart_out=restart_out,
                dumps_dir=paths["dumps_dir"], settled_file=paths["settled_file"])
    parts = ["header"]
    parts.append("box_create" if chunk.index == 0 else "box_restart")
    parts.append("model_hooke" if scene.contact_model == "hooke" else "model_hertz")
    text = [render_template(p, vals) for p in parts]
    text.append(render_template("model_common", vals))
    text.append(liquid_block if scene.liquid_mode != "off" else render_template("liquid_dry", vals))
    if chunk.index == 0:
        text += [render_template("particle_template", {**vals, **t}) for t in particle_templates(scene)]
        text.append(render_template("fill", {**vals, **distribution_values(scene)}))
    sheared = chunk.stage in ("shear", "burst")
    if chunk.stage == "burst":  # the shear continued, dumped densely into dumps/burst/
        vals.update(dump_steps=scene.burst_dump_steps, dumps_dir=paths["burst_dir"])
    if sheared and scene.liquid_mode != "off":
        text.append(render_template("bridges_compute", vals))
    if sheared:
        if chunk.stage == "shear" and chunk.first_of_stage and scene.liquid_mode != "off":
            text.append(render_template("films", {**vals, **films_values(scene)}))
        text.append(render_template("shear", vals))
    text.append(render_template("output", vals))
    if sheared:
        text.append(render_template("dumps", vals))
        if scene.liquid_mode != "off":
            text.append(render_template("bridges", vals))
    text.append(render_template("run", vals))
    if chunk.stage == "settle" and chunk.last_of_stage:
        text.append(render_template("settled", vals))
    text.append(render_template("restart", vals))
    return "\n".join(text)
