# SPDX-License-Identifier: GPL-2.0-or-later
"""SI <-> non-dimensional units of the continuum model (docs/model.md §2).

Lengths are scaled by the particle diameter d_p, time by the shear rate at the initial
peak near the surface, gdot_c^s = sqrt(2/pi) (V / W_top) exp(-3/2), velocities by
d_p gdot_c^s and the migration coefficient C_liq (a squared length, since
dQ/dt = C_liq lap(gdot Q)) by d_p^2.  Q (liquid volume per unit volume) is already
dimensionless.  Every output that holds non-dimensional numbers records
``Scales.as_attrs()`` so that a reader can go back to SI.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from continuum.profiles import reference_shear_rate
from workflow.errors import UserError


@dataclass(frozen=True)
class Scales:
    """The three SI inputs of the scaling: d_p (m), V (m/s), W_top (m)."""

    d_p: float
    V: float
    W_top: float

    def __post_init__(self):
        for name in ("d_p", "V", "W_top"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise UserError(f"unit scales: {name} must be a positive finite number, got {v!r}")

    # --- the scales -------------------------------------------------------------------
    @property
    def length_m(self) -> float:
        """One non-dimensional length unit in metres (= d_p)."""
        return self.d_p

    @property
    def shear_rate_1_s(self) -> float:
        """gdot_c^s in 1/s: one non-dimensional shear-rate unit."""
        return reference_shear_rate(self.V, self.W_top)

    @property
    def time_s(self) -> float:
        """One non-dimensional time unit in seconds (= 1/gdot_c^s)."""
        return 1.0 / self.shear_rate_1_s

    @property
    def velocity_m_s(self) -> float:
        return self.d_p * self.shear_rate_1_s

    @property
    def c_liq_m2(self) -> float:
        """One non-dimensional C_liq unit in m^2 (= d_p^2)."""
        return self.d_p ** 2

    # --- conversions (work on floats and numpy arrays alike) ----------------------------
    def length_to_nd(self, x_m):
        return x_m / self.length_m

    def length_to_si(self, x):
        return x * self.length_m

    def time_to_nd(self, t_s):
        return t_s / self.time_s

    def time_to_si(self, t):
        return t * self.time_s

    def velocity_to_nd(self, v_m_s):
        return v_m_s / self.velocity_m_s

    def velocity_to_si(self, v):
        return v * self.velocity_m_s

    def shear_rate_to_nd(self, gdot_1_s):
        return gdot_1_s / self.shear_rate_1_s

    def c_liq_to_nd(self, c_m2):
        return c_m2 / self.c_liq_m2

    def c_liq_to_si(self, c):
        return c * self.c_liq_m2

    @property
    def V_nd(self) -> float:
        """V* = V / (d_p gdot_c^s) (22.73 for the paper scene)."""
        return self.velocity_to_nd(self.V)

    def as_attrs(self) -> dict:
        """Flat dict of the inputs and derived scales, for JSON / HDF5 attributes."""
        return {
            **{f"input_{k}": v for k, v in asdict(self).items()},
            "length_scale_m": self.length_m,
            "time_scale_s": self.time_s,
            "shear_rate_scale_1_s": self.shear_rate_1_s,
            "velocity_scale_m_s": self.velocity_m_s,
            "c_liq_scale_m2": self.c_liq_m2,
            "V_nd": self.V_nd,
            "definition": "docs/model.md §2: length/d_p, time*gdot_c^s, gdot_c^s=sqrt(2/pi)(V/W_top)exp(-3/2), "
                          "C_liq/d_p^2",
        }

    @classmethod
    def from_attrs(cls, attrs: dict) -> "Scales":
        return cls(d_p=float(attrs["input_d_p"]), V=float(attrs["input_V"]), W_top=float(attrs["input_W_top"]))
