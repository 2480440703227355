# SPDX-License-Identifier: GPL-2.0-or-later
"""Split-bottom shear cell scenes: TOML file -> validated `Scene` in SI units.

A scene file has the sections below; every key names its unit (``_m``, ``_s``, ``_kg_m3``,
``_dp`` = particle diameters, ``_dp3`` = d_p^3, ``_deg``, ...); keys without a unit are
dimensionless.  Anything a scene leaves out takes the default in ``DEFAULTS`` (documented in
docs/scenes.md).  A length may be given either in metres (``*_m``) or in particle diameters
(``*_dp``), never both.  Validation raises `UserError` with one line naming file, key and value.

Collision time of the linear spring-dashpot (hooke) contact, m_eff = m/2 for two equal spheres:
    t_c = pi / sqrt(k_n/m_eff - (gamma_n/2)^2),   gamma_n = 2 zeta sqrt(k_n/m_eff)   [1/s]
    zeta = -ln(e) / sqrt(pi^2 + ln(e)^2)
and of the Hertz contact at the impact speed v (Johnson 1985):
    t_c = 2.868 (m_eff^2 / (R_eff E_eff^2 v))^(1/5),  E_eff = E / (2 (1 - nu^2)),  R_eff = R/2.
"""
from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

from workflow.errors import UserError
from workflow.layout import check_name, scenes_dir

LIQUID_MODES = ("off", "passive", "full")
CONTACT_MODELS = ("hooke", "hertz")
#: particle size distributions (docs/scenes.md [particles]); the number-mean diameter is d_p
SIZE_DISTRIBUTIONS = ("mono", "uniform_radius", "lognormal")
#: how the initial liquid is shared among particles of different sizes (docs/scenes.md [liquid])
INITIAL_FILMS = ("volume", "surface")
#: radius classes of a polydisperse bed: LIGGGHTS 3.8's particle templates have a constant radius
#: only, so a distribution is SIZE_CLASSES templates of equal number weight
#: (fix particledistribution/discrete/numberbased)
SIZE_CLASSES = 10
#: the largest seed: the insertion seeds are primes 10007 + 1000 seed + ... (workflow/dem/deck.py),
#: so a larger seed would share another seed's random streams
MAX_SEED = 99_999
#: the largest scene file read (a scene is a page of keys)
MAX_SCENE_BYTES = 1 << 20
#: the particle diameters a scene may have, m (powders to gravel; outside it a unit is wrong)
DIAMETER_RANGE_M = (1e-6, 1.0)
#: the widest lognormal a scene may ask for (sigma of ln r)
MAX_SIGMA_LN = 0.5

# section -> key -> default (None: no default / optional).  Lengths in the [cell] section and
# the bridge volumes also accept the _dp / _dp3 spelling (see _ALIASES).
DEFAULTS: dict[str, dict[str, object]] = {
    "particles": {
        "diameter_m": 2.2e-3,                   # d_p: the number-mean diameter
        "density_kg_m3": 2000.0,
        "size_distribution": "mono",
        "radius_ratio": None,                   # r_max / r_min, uniform_radius
        "sigma_ln": None,                       # standard deviation of ln r, lognormal
    },
    "contact": {
        "model": "hooke",
        "normal_stiffness_N_m": 120.0,          # hooke
        "tangential_stiffness_ratio": 2.0 / 7.0,  # k_t / k_n, hooke
        "youngs_modulus_Pa": 5.0e6,             # hertz
        "poisson_ratio": 0.45,                  # hertz
        "impact_velocity_m_s": None,            # hertz t_c; default sqrt(g d_p)
        "restitution": 0.5,
        "friction": 0.5,
    },
    "liquid": {
        "mode": "full",
        "surface_tension_N_m": 0.020,
        "contact_angle_deg": 20.0,
        "max_bridge_volume_m3": None,           # default 0.007 d_p^3
        "min_bridge_volume_m3": 0.0,
        "distribution_coefficient": 1.0,
        "liquid_content_m3_m3": 6.9e-3,         # Q0, see docs/scenes.md
        "film_volume_per_particle_m3": None,    # alternative to Q0
        "initial_film": "volume",               # film per particle proportional to its volume or surface
    },
    "cell": {
        "width_m": None,                        # L
        "periodic_length_m": None,              # L_y
        "fill_height_m": None,                  # H
        "packing_fraction": 0.6,
        "wall_roughness_dp": 0.2,
        "side_wall_extra_height_dp": 2.0,
    },
    "shear": {
        "velocity_m_s": 0.018,                  # V: halves move at -V/2, +V/2
    },
    "time": {
        "timestep_fraction_tc": 0.02,
        "fill_duration_s": 0.15,
        "settle_duration_s": 0.25,
        "shear_duration_s": None,
        "thermo_interval_s": None,              # default dump_interval_s / 5
        "dump_interval_s": None,
        "checkpoint_interval_s": None,
        "burst_duration_s": 0.0,                # dense dumps after the shear (micro estimator)
        "burst_dump_interval_s": 0.01,
    },
    "run": {
        "seed": 5489,
        "gravity_m_s2": 10.0,
    },
}
# key in the file -> (canonical key, factor kind)
_ALIASES = {
    "cell": {"width_dp": "width_m", "periodic_length_dp": "periodic_length_m",
             "fill_height_dp": "fill_height_m"},
    "liquid": {"max_bridge_volume_dp3": "max_bridge_volume_m3",
               "min_bridge_volume_dp3": "min_bridge_volume_m3",
               "film_volume_per_particle_dp3": "film_volume_per_particle_m3"},
}
MAX_TIMESTEP_FRACTION = 0.2
#: below t_c/1000 a run only costs more (the paper uses t_c/50; 1e-12 t_c passed once and made
#: LIGGGHTS stop on a step count beyond its 32-bit run length)
MIN_TIMESTEP_FRACTION = 1e-3


@dataclass(frozen=True)
class Scene:
    """A validated scene, all values SI (m, s, kg, N, Pa, rad where stated)."""

    name: str
    source: str
    diameter_m: float
    density_kg_m3: float
    contact_model: str
    normal_stiffness_N_m: float
    tangential_stiffness_ratio: float
    youngs_modulus_Pa: float
    poisson_ratio: float
    impact_velocity_m_s: float
    restitution: float
    friction: float
    liquid_mode: str
    surface_tension_N_m: float
    contact_angle_deg: float
    max_bridge_volume_m3: float
    min_bridge_volume_m3: float
    distribution_coefficient: float
    liquid_content_m3_m3: float | None
    film_volume_per_particle_m3: float | None
    width_m: float
    periodic_length_m: float
    fill_height_m: float
    packing_fraction: float
    wall_roughness_dp: float
    side_wall_extra_height_dp: float
    shear_velocity_m_s: float
    timestep_fraction_tc: float
    fill_duration_s: float
    settle_duration_s: float
    shear_duration_s: float
    thermo_interval_s: float
    dump_interval_s: float
    checkpoint_interval_s: float
    burst_duration_s: float
    burst_dump_interval_s: float
    seed: int
    gravity_m_s2: float
    size_distribution: str = "mono"
    radius_ratio: float | None = None
    sigma_ln: float | None = None
    initial_film: str = "volume"

    # ---- derived quantities -------------------------------------------------------------
    @property
    def radius_m(self) -> float:
        """The number-mean radius d_p / 2."""
        return 0.5 * self.diameter_m

    @property
    def polydisperse(self) -> bool:
        return self.size_distribution != "mono"

    def size_classes(self) -> tuple[tuple[float, float], ...]:
        """(radius [m], number fraction) of the particle templates; their number-mean radius is
        d_p / 2.  uniform_radius: SIZE_CLASSES bin centres of r_min..r_max, r_max = radius_ratio
        r_min.  lognormal: the centres in probability of SIZE_CLASSES equal-probability bins of
        ln r ~ N(mu, sigma_ln), scaled to the mean."""
        if not self.polydisperse:
            return ((self.radius_m, 1.0),)
        k = [(i + 0.5) / SIZE_CLASSES for i in range(SIZE_CLASSES)]
        if self.size_distribution == "uniform_radius":
            r_min = 2.0 * self.radius_m / (1.0 + self.radius_ratio)
            r = [r_min * (1.0 + (self.radius_ratio - 1.0) * f) for f in k]
        else:
            from statistics import NormalDist
            r = [math.exp(self.sigma_ln * NormalDist().inv_cdf(f)) for f in k]
        scale = self.radius_m / (sum(r) / len(r))
        return tuple((ri * scale, 1.0 / SIZE_CLASSES) for ri in r)

    @property
    def min_radius_m(self) -> float:
        return min(r for r, _ in self.size_classes())

    @property
    def particle_volume_m3(self) -> float:
        """Mean particle volume (number mean of 4/3 pi r^3)."""
        if not self.polydisperse:
            return math.pi / 6.0 * self.diameter_m**3
        return sum(w * 4.0 / 3.0 * math.pi * r**3 for r, w in self.size_classes())

    @property
    def mass_kg(self) -> float:
        """Mean particle mass."""
        return self.density_kg_m3 * self.particle_volume_m3

    @property
    def meff_kg(self) -> float:
        """m_eff of the collision that sets the time step: two particles of the smallest class."""
        if not self.polydisperse:
            return 0.5 * self.mass_kg
        return 0.5 * self.density_kg_m3 * 4.0 / 3.0 * math.pi * self.min_radius_m**3

    @property
    def damping_ratio(self) -> float:
        le = math.log(self.restitution)
        return -le / math.sqrt(math.pi**2 + le**2)

    @property
    def gamman_per_s(self) -> float:
        """hooke/stiffness gamman (non-absolute damping: force = gamman m_eff v_n) [1/s]."""
        return 2.0 * self.damping_ratio * math.sqrt(self.normal_stiffness_N_m / self.meff_kg)

    @property
    def collision_time_s(self) -> float:
        if self.contact_model == "hooke":
            w0 = math.sqrt(self.normal_stiffness_N_m / self.meff_kg)
            return math.pi / (w0 * math.sqrt(1.0 - self.damping_ratio**2))
        e_eff = self.youngs_modulus_Pa / (2.0 * (1.0 - self.poisson_ratio**2))
        r_eff = 0.5 * (self.min_radius_m if self.polydisperse else self.radius_m)
        return 2.868 * (self.meff_kg**2 / (r_eff * e_eff**2 * self.impact_velocity_m_s)) ** 0.2

    @property
    def timestep_s(self) -> float:
        return self.timestep_fraction_tc * self.collision_time_s

    @property
    def n_free(self) -> int:
        """Free particles inserted: packing_fraction * L L_y H / V_p."""
        vol = self.width_m * self.periodic_length_m * self.fill_height_m
        return int(round(self.packing_fraction * vol / self.particle_volume_m3))

    def steps(self, seconds: float) -> int:
        return max(1, int(round(seconds / self.timestep_s)))

    @property
    def thermo_steps(self) -> int:
        return self.steps(self.thermo_interval_s)

    @property
    def dump_steps(self) -> int:
        """Dump interval, a multiple of the thermo interval."""
        t = self.thermo_steps
        return t * max(1, int(round(self.dump_interval_s / self.timestep_s / t)))

    @property
    def checkpoint_steps(self) -> int:
        """Checkpoint (chunk) length, a multiple of the dump interval."""
        d = self.dump_steps
        return d * max(1, int(round(self.checkpoint_interval_s / self.timestep_s / d)))

    @property
    def burst_dump_steps(self) -> int:
        """Dump interval of the burst stage (shear continued with dense dumps, dumps/burst/)."""
        return self.steps(self.burst_dump_interval_s)

    @property
    def burst_steps(self) -> int:
        """Burst length, a multiple of its dump interval (0: no burst)."""
        if self.burst_duration_s <= 0:
            return 0
        d = self.burst_dump_steps
        return d * max(1, math.ceil(self.burst_duration_s / self.timestep_s / d - 1e-9))

    def stage_steps(self, seconds: float) -> int:
        """A stage length rounded up to a multiple of the dump interval."""
        d = self.dump_steps
        return d * max(1, math.ceil(seconds / self.timestep_s / d - 1e-9))

    def to_dict(self) -> dict:
        return asdict(self)

    def digest(self) -> str:
        """Hash of every value that changes the simulation (not the name or file path).  The keys
        added with polydispersity enter only when they differ from their default, so that a
        monodisperse scene keeps the digest its runs recorded."""
        data = {k: v for k, v in asdict(self).items() if k not in ("name", "source")
                and not (k in _LATE_DEFAULTS and v == _LATE_DEFAULTS[k])}
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


#: the Scene fields added after runs were shipped, at their default (Scene.digest)
_LATE_DEFAULTS = {"size_distribution": "mono", "radius_ratio": None, "sigma_ln": None, "initial_film": "volume"}


# ---- loading and validation ---------------------------------------------------------------
def scene_path(scene: str) -> Path:
    """A scene name (dem_inputs/scenes/NAME.toml) or a path to a .toml file."""
    p = Path(scene)
    if p.suffix == ".toml" or p.exists():
        path = p
    else:
        path = scenes_dir() / f"{scene}.toml"
    if not path.is_file():
        known = ", ".join(sorted(q.stem for q in scenes_dir().glob("*.toml")))
        raise UserError(f"scene file {path} not found (shipped scenes: {known})")
    return path


def load_scene(scene: str) -> Scene:
    """Read, complete with defaults and validate a scene; UserError names file/key/value."""
    path = scene_path(scene)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise UserError(f"{path}: cannot read ({exc.strerror})") from None
    if size > MAX_SCENE_BYTES:   # a scene is a page of keys: refuse a huge file before reading it
        raise UserError(f"{path}: {size} bytes, more than a scene file's {MAX_SCENE_BYTES} (not a scene file?)")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:       # TOML is UTF-8 (a binary file, a latin-1 comment)
        raise UserError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); TOML files are UTF-8") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read ({exc.strerror})") from None
    return scene_from_dict(raw, name=path.stem, source=str(path))


def _merge(raw: dict, src: str) -> dict[str, dict[str, object]]:
    values = {sec: dict(keys) for sec, keys in DEFAULTS.items()}
    for sec, keys in raw.items():
        if sec == "name":
            continue
        if sec not in DEFAULTS:
            raise UserError(f"{src}: unknown section [{sec}] (known: {', '.join(DEFAULTS)})")
        if not isinstance(keys, dict):
            raise UserError(f"{src}: [{sec}] must be a table of keys, got {keys!r}")
        seen = set()
        for key, val in keys.items():
            canon = _ALIASES.get(sec, {}).get(key, key)
            if canon not in DEFAULTS[sec]:
                raise UserError(f"{src}: unknown key {sec}.{key} = {val!r}")
            if canon in seen:
                raise UserError(f"{src}: {sec}.{key} given twice (in _m and _dp form)")
            seen.add(canon)
            values[sec][canon] = (key, val)
    return values


def _num(src, sec, key, val, *, positive=True, allow_zero=False):
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        raise UserError(f"{src}: {sec}.{key} = {val!r} must be a number")
    v = float(val)
    if not math.isfinite(v):
        raise UserError(f"{src}: {sec}.{key} = {val!r} must be finite")
    if positive and (v < 0 or (v == 0 and not allow_zero)):
        kind = "negative" if v < 0 else "zero"
        raise UserError(f"{src}: {sec}.{key} = {val!r} is {kind}; it must be > 0"
                        + (" or = 0" if allow_zero else ""))
    return v


class _Values:
    """The merged values of one scene (file entries over DEFAULTS) with checked getters; every
    message names the scene file and the key as the file spells it."""

    def __init__(self, raw: dict, src: str):
        self.src = src
        self.v = _merge(raw, src)

    def get(self, sec, key, *, required=False, positive=True, allow_zero=False, d_p=None, power=1):
        """The number at sec.key (a _dp / _dp3 spelling converted with d_p**power), or None."""
        entry = self.v[sec][key]
        if isinstance(entry, tuple):
            given_key, val = entry
            x = _num(self.src, sec, given_key, val, positive=positive, allow_zero=allow_zero)
            if given_key != key:  # _dp / _dp3 spelling
                x *= d_p**power
            return x
        if entry is None:
            if required:
                raise UserError(f"{self.src}: missing key {sec}.{key}")
            return None
        return float(entry)

    def given(self, sec, key) -> str:
        """The key as spelled in the file (e.g. width_dp), for messages."""
        entry = self.v[sec][key]
        return f"{sec}.{entry[0] if isinstance(entry, tuple) else key}"

    def in_file(self, sec, key) -> bool:
        return isinstance(self.v[sec][key], tuple)

    def raw(self, sec, key):
        """The value as given (or its default), unchecked."""
        entry = self.v[sec][key]
        return entry[1] if isinstance(entry, tuple) else entry

    def fail(self, message: str):
        raise UserError(f"{self.src}: {message}")


def _particles(v: _Values) -> dict:
    """[particles]: d_p, density and the size distribution (radius_ratio or sigma_ln as it needs)."""
    dist = v.raw("particles", "size_distribution")
    if dist not in SIZE_DISTRIBUTIONS:
        v.fail(f"particles.size_distribution = {dist!r} must be one of {', '.join(SIZE_DISTRIBUTIONS)}")
    needs = {"uniform_radius": "radius_ratio", "lognormal": "sigma_ln"}.get(dist)
    for key in ("radius_ratio", "sigma_ln"):
        if v.in_file("particles", key) and key != needs:
            v.fail(f"particles.{key} is given, but particles.size_distribution = {dist!r} does not use it"
                   + (f" (it uses {needs})" if needs else ""))
    ratio = sigma = None
    if dist == "uniform_radius":
        ratio = v.get("particles", "radius_ratio", required=True, positive=False)
        if not ratio >= 1.0:
            v.fail(f"particles.radius_ratio = {ratio!r} must be >= 1 (r_max / r_min)")
        if ratio > 4.0:
            v.fail(f"particles.radius_ratio = {ratio!r} is above 4: the small particles would fall through the "
                   "pores of the large ones and the time step would be set by particles 4x smaller")
    elif dist == "lognormal":
        sigma = v.get("particles", "sigma_ln", required=True)
        if sigma > MAX_SIGMA_LN:
            v.fail(f"particles.sigma_ln = {sigma!r} is above {MAX_SIGMA_LN} (the tails of a wider lognormal "
                   "are more than 4x the mean radius apart)")
    d_p = v.get("particles", "diameter_m")
    if not DIAMETER_RANGE_M[0] <= d_p <= DIAMETER_RANGE_M[1]:
        v.fail(f"particles.diameter_m = {d_p!r} lies outside {DIAMETER_RANGE_M[0]:g} .. {DIAMETER_RANGE_M[1]:g} m "
               "(a grain of a granular bed; the key is in metres)")
    return {"diameter_m": d_p, "density_kg_m3": v.get("particles", "density_kg_m3"),
            "size_distribution": dist, "radius_ratio": ratio, "sigma_ln": sigma}


def _contact(v: _Values, d_p: float) -> dict:
    """[contact] (and run.gravity_m_s2, which sets the default impact velocity sqrt(g d_p))."""
    model = v.raw("contact", "model")
    if model not in CONTACT_MODELS:
        v.fail(f"contact.model = {model!r} must be one of {', '.join(CONTACT_MODELS)}")
    restitution = v.get("contact", "restitution")
    if not 0.0 < restitution < 1.0:
        v.fail(f"contact.restitution = {restitution!r} must lie in (0, 1)")
    friction = v.get("contact", "friction", allow_zero=True)
    g = v.get("run", "gravity_m_s2")
    impact = v.get("contact", "impact_velocity_m_s")
    if impact is None:
        impact = math.sqrt(g * d_p)
    poisson = v.get("contact", "poisson_ratio", allow_zero=True)
    if not poisson < 0.5:
        v.fail(f"contact.poisson_ratio = {poisson!r} must be < 0.5")
    return {"contact_model": model, "normal_stiffness_N_m": v.get("contact", "normal_stiffness_N_m"),
            "tangential_stiffness_ratio": v.get("contact", "tangential_stiffness_ratio"),
            "youngs_modulus_Pa": v.get("contact", "youngs_modulus_Pa"), "poisson_ratio": poisson,
            "impact_velocity_m_s": impact, "restitution": restitution, "friction": friction,
            "gravity_m_s2": g}


def _liquid(v: _Values, d_p: float) -> dict:
    mode = v.raw("liquid", "mode")
    if mode not in LIQUID_MODES:
        v.fail(f"liquid.mode = {mode!r} must be one of {', '.join(LIQUID_MODES)}")
    theta = v.get("liquid", "contact_angle_deg", allow_zero=True)
    if theta >= 90.0:
        v.fail(f"liquid.contact_angle_deg = {theta!r} must be < 90 (a non-wetting liquid forms no bridges)")
    vmax = v.get("liquid", "max_bridge_volume_m3", d_p=d_p, power=3)
    if vmax is None:
        vmax = 0.007 * d_p**3
    vmin = v.get("liquid", "min_bridge_volume_m3", allow_zero=True, d_p=d_p, power=3)
    if vmin >= vmax:
        v.fail(f"liquid.min_bridge_volume_m3 = {vmin!r} must be below max_bridge_volume_m3 = {vmax!r}")
    chi = v.get("liquid", "distribution_coefficient", allow_zero=True)
    if chi > 1.0:
        v.fail(f"liquid.distribution_coefficient = {chi!r} must lie in [0, 1]")
    film = v.get("liquid", "film_volume_per_particle_m3", allow_zero=True, d_p=d_p, power=3)
    if film is not None and v.in_file("liquid", "liquid_content_m3_m3"):
        v.fail("give liquid.liquid_content_m3_m3 or liquid.film_volume_per_particle_m3, not both")
    q0 = None if film is not None else v.get("liquid", "liquid_content_m3_m3", allow_zero=True)
    initial = v.raw("liquid", "initial_film")
    if initial not in INITIAL_FILMS:
        v.fail(f"liquid.initial_film = {initial!r} must be one of {', '.join(INITIAL_FILMS)}")
    return {"initial_film": initial, "liquid_mode": mode, "surface_tension_N_m": v.get("liquid", "surface_tension_N_m", allow_zero=True),
            "contact_angle_deg": theta, "max_bridge_volume_m3": vmax, "min_bridge_volume_m3": vmin,
            "distribution_coefficient": chi, "liquid_content_m3_m3": q0, "film_volume_per_particle_m3": film}


def _cell(v: _Values, d_p: float, q0: float | None, film: float | None) -> dict:
    """[cell]; also checks that the liquid (Q0 or film per particle) fits in the pores."""
    L = v.get("cell", "width_m", required=True, d_p=d_p)
    Ly = v.get("cell", "periodic_length_m", required=True, d_p=d_p)
    H = v.get("cell", "fill_height_m", required=True, d_p=d_p)
    phi = v.get("cell", "packing_fraction")
    if not phi < 0.74:
        v.fail(f"cell.packing_fraction = {phi!r} must be < 0.74 (densest packing)")
    for value, key, symbol, least in ((Ly, "periodic_length_m", "L_y", 3.0), (L, "width_m", "L", 6.0),
                                      (H, "fill_height_m", "H", 2.0)):
        if value < least * d_p:
            v.fail(f"{v.given('cell', key)} gives {symbol} = {value:.6g} m, below {least:g} d_p = "
                   f"{least * d_p:.6g} m")
    if q0 is not None and q0 >= 1.0 - phi:
        v.fail(f"liquid.liquid_content_m3_m3 = {q0!r} exceeds what the pores hold "
               f"(1 - packing_fraction = {1.0 - phi:.3g})")
    if film is not None and film >= (1.0 - phi) / phi * math.pi / 6.0 * d_p**3:
        v.fail(f"liquid.film_volume_per_particle_m3 = {film!r} exceeds what the pores hold per particle")
    rough = v.get("cell", "wall_roughness_dp", allow_zero=True)
    if rough > 0.5:
        v.fail(f"cell.wall_roughness_dp = {rough!r} must be <= 0.5")
    return {"width_m": L, "periodic_length_m": Ly, "fill_height_m": H, "packing_fraction": phi,
            "wall_roughness_dp": rough,
            "side_wall_extra_height_dp": v.get("cell", "side_wall_extra_height_dp", allow_zero=True)}


def _time(v: _Values) -> dict:
    frac = v.get("time", "timestep_fraction_tc")
    if frac > MAX_TIMESTEP_FRACTION:
        v.fail(f"time.timestep_fraction_tc = {frac!r} is above {MAX_TIMESTEP_FRACTION} t_c (unstable contacts)")
    if frac < MIN_TIMESTEP_FRACTION:
        v.fail(f"time.timestep_fraction_tc = {frac!r} is below {MIN_TIMESTEP_FRACTION:g} t_c; it must lie in "
               f"[{MIN_TIMESTEP_FRACTION:g}, {MAX_TIMESTEP_FRACTION:g}] (the paper uses 0.02)")
    shear_s = v.get("time", "shear_duration_s", required=True)
    dump_s = v.get("time", "dump_interval_s", required=True)
    thermo_s = v.get("time", "thermo_interval_s")
    return {"timestep_fraction_tc": frac, "shear_duration_s": shear_s, "dump_interval_s": dump_s,
            "thermo_interval_s": dump_s / 5.0 if thermo_s is None else thermo_s,
            "checkpoint_interval_s": v.get("time", "checkpoint_interval_s", required=True),
            "burst_duration_s": v.get("time", "burst_duration_s", allow_zero=True),
            "burst_dump_interval_s": v.get("time", "burst_dump_interval_s"),
            "fill_duration_s": v.get("time", "fill_duration_s"),
            "settle_duration_s": v.get("time", "settle_duration_s")}


def _seed(v: _Values) -> int:
    seed = v.raw("run", "seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 < seed <= MAX_SEED:
        v.fail(f"run.seed = {seed!r} must be an integer in 1 .. {MAX_SEED}")
    return seed


def _check_steps(v: _Values, scene: Scene) -> None:
    """What needs the time step: dump interval, burst (liquid, interval within the burst)."""
    if scene.dump_interval_s < scene.timestep_s:
        v.fail(f"time.dump_interval_s = {scene.dump_interval_s!r} is below the time step "
               f"{scene.timestep_s:.3g} s")
    burst_s, burst_dump_s = scene.burst_duration_s, scene.burst_dump_interval_s
    if burst_s > 0 and scene.liquid_mode == "off":
        v.fail(f"time.burst_duration_s = {burst_s!r} needs liquid (the burst dumps bridges); liquid.mode is 'off'")
    if burst_s > 0 and not scene.timestep_s <= burst_dump_s < burst_s:
        v.fail(f"time.burst_dump_interval_s = {burst_dump_s!r} must lie between the time step "
               f"{scene.timestep_s:.3g} s and time.burst_duration_s")


def scene_from_dict(raw: dict, name: str = "scene", source: str = "<dict>") -> Scene:
    """A validated Scene from the tables of a scene file (``source`` names it in messages)."""
    try:
        return _scene_from_dict(raw, name, source)
    except (OverflowError, ZeroDivisionError) as exc:  # e.g. diameter_m = 1e200: d_p^3 overflows
        raise UserError(f"{source}: the scene's values are out of the floating-point range ({exc}); "
                        "check the units of the keys") from None


def _scene_from_dict(raw: dict, name: str, source: str) -> Scene:
    v = _Values(raw, source)
    particles = _particles(v)
    d_p = particles["diameter_m"]
    contact = _contact(v, d_p)
    liquid = _liquid(v, d_p)
    if particles["size_distribution"] != "mono" and liquid["film_volume_per_particle_m3"] is not None:
        v.fail("liquid.film_volume_per_particle_m3 is one film for equal particles; a polydisperse bed "
               "(particles.size_distribution = " f"{particles['size_distribution']!r}) takes "
               "liquid.liquid_content_m3_m3, shared by liquid.initial_film")
    cell = _cell(v, d_p, liquid["liquid_content_m3_m3"], liquid["film_volume_per_particle_m3"])
    V = v.get("shear", "velocity_m_s", allow_zero=True)
    if V == 0.0:
        v.fail("shear.velocity_m_s = 0: the halves do not move, so there is no shear band and no migration to "
               "measure; give the wall speed V > 0")
    timing = _time(v)
    given = "name" in raw
    scene_name = raw.get("name", name)
    try:  # the name becomes the run folder (workflow.layout.check_name)
        check_name(scene_name, "scene name" + (" (top-level key 'name')" if given else " (the file name)"))
    except UserError as exc:
        v.fail(str(exc))
    scene = Scene(name=scene_name, source=source, **particles, **contact, **liquid, **cell,
                  shear_velocity_m_s=V, **timing, seed=_seed(v))
    _check_steps(v, scene)
    if scene.n_free < 1:
        v.fail(f"the cell holds {scene.n_free} free particles (cell.packing_fraction = {scene.packing_fraction!r} of "
               f"L L_y H = {scene.width_m * scene.periodic_length_m * scene.fill_height_m:.3g} m^3); raise the packing "
               "fraction or the cell")
    return scene
