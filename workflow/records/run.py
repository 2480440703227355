# SPDX-License-Identifier: GPL-2.0-or-later
"""dem/run.json: what a DEM run is, in SI units (written by workflow.dem.runner.run_record;
the keys: docs/scenes.md, "run.json")."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from workflow.errors import UserError
from workflow.records.base import Record

#: lengths, times and speeds, each a number > 0 where the file has it
POSITIVE = ("d_p", "density", "particle_mass", "V", "L", "L_y", "H", "H_bed", "dt", "collision_time",
            "timestep_fraction_tc")


@dataclass(frozen=True, kw_only=True)
class RunRecord(Record):
    """One DEM run: particle diameter d_p (m), density (kg/m^3), particle mass (kg), wall speed
    V (m/s), cell width L, periodic length L_y, fill height H and settled bed height H_bed (m),
    Q0 (liquid volume per bed volume), the time step dt and collision time (s), the dump and
    checkpoint steps, the dumps' column names and the scene's physics as run.

    Every run of today's code writes every field; a reader takes the ones it needs through
    ``require`` (Record), which names the file and the field when one is absent or null (the
    cg stage needs only dt and the bridge columns, the analysis the scales)."""

    WHAT = "DEM run description; run `wetshear dem run SCENE`"

    scene: str | None = None
    scene_file: str | None = None
    units: str | None = None
    d_p: float | None = None
    density: float | None = None
    particle_mass: float | None = None
    V: float | None = None
    L: float | None = None
    L_y: float | None = None
    H: float | None = None
    H_bed: float | None = None
    Q0: float | None = None
    Q0_definition: str | None = None
    film_volume_per_particle: float | None = None
    n_free: int | None = None
    gravity: list | None = None
    dt: float | None = None
    collision_time: float | None = None
    timestep_fraction_tc: float | None = None
    geometry: dict | None = None
    particles: dict | None = None  # size distribution (older runs: monodisperse, absent)
    contact: dict | None = None
    liquid: dict | None = None
    steps: dict | None = None
    shear_start_step: int | None = None
    shear_start_time: float | None = None
    dump_steps: list | None = None
    dump_times: list | None = None
    dump_times_since_shear_start: list | None = None
    atoms_columns: list | None = None
    bridges_columns: list | None = None  # null: no liquid model, no bridge dump
    thermo_columns: list | None = None
    checkpoint_steps: int | None = None
    seed: int | None = None
    burst: dict | None = None

    @classmethod
    def validate(cls, vals: dict, path: Path) -> None:
        for k in POSITIVE:
            if vals.get(k) is not None and not vals[k] > 0:
                raise UserError(f"{path}: field {k!r} must be > 0, got {vals[k]!r}")
        cols = vals.get("bridges_columns")
        if cols is not None and not all(isinstance(c, str) for c in cols):
            raise UserError(f"{path}: field 'bridges_columns' must be a list of column names or null, got {cols!r}")

    @property
    def shear_s(self) -> float | None:
        """Seconds of shear the dumps cover (the last dump since the start of shearing)."""
        t = self.dump_times_since_shear_start
        return float(t[-1]) if t else None

    @property
    def liquid_mode(self) -> str:
        return str((self.liquid or {}).get("mode", "off"))
