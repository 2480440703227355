# SPDX-License-Identifier: GPL-2.0-or-later
"""The coarse-grained fields of a run, in memory (what coarse_grain.hdf5 writes and reads)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FIELD_UNITS = {
    "Q": "1 (liquid volume per volume)",
    "Q_film": "1 (liquid volume per volume)",
    "Q_bridge": "1 (liquid volume per volume)",
    "solid_fraction": "1 (solid volume per volume)",
    "rho": "kg/m^3 (dump mass unit per length unit^3)",
    "py": "kg/(m^2 s) (momentum density along y)",
    "saturation": "1 (liquid volume per solid volume, Q / solid_fraction; NaN where solid_fraction < 1e-6 max)",
    "vy": "m/s (p_y / rho; NaN where rho < 1e-6 max rho)",
    "shear_rate": "1/s (d v_y / d x)",
    "count": "particle centres per cell, summed over the window's snapshots",
}
FIELD_NAMES = tuple(FIELD_UNITS)


@dataclass
class CGFields:
    """x (nx), z (nz) cell centres; t (nt) window centre times (s if dt was known, else
    timesteps: see attrs['t_unit']); step (nt) window centre timesteps; fields name ->
    (nt, nz, nx); scalars name -> (nt) window means of per-snapshot totals (liquid_total,
    liquid_in_domain, ... ) plus n_snapshots; attrs: kernel width, units, window, sources."""

    x: np.ndarray
    z: np.ndarray
    t: np.ndarray
    step: np.ndarray
    fields: dict[str, np.ndarray]
    scalars: dict[str, np.ndarray]
    attrs: dict = field(default_factory=dict)

    def __getattr__(self, name):
        fields = self.__dict__.get("fields", {})
        if name in fields:
            return fields[name]
        raise AttributeError(name)

    def __getitem__(self, name):
        if name in self.fields:
            return self.fields[name]
        if name in self.scalars:
            return self.scalars[name]
        return getattr(self, name)

    @property
    def dx(self) -> float:
        return float(self.attrs["dx"])

    @property
    def dz(self) -> float:
        return float(self.attrs["dz"])

    @property
    def length_y(self) -> float:
        return float(self.attrs["length_y"])

    def integral(self, name: str) -> np.ndarray:
        """Volume integral (nt) of a field over the domain: sum * dx * dz * L_y."""
        return np.nansum(self.fields[name], axis=(1, 2)) * self.dx * self.dz * self.length_y
