# SPDX-License-Identifier: GPL-2.0-or-later
"""The (x, z) grid of the coarse-grained fields (y is averaged over its periodic length)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Grid:
    """A regular grid of nx x nz cells over [x_lo, x_hi] x [z_lo, z_hi] (dump length unit).

    periodic_x / periodic_z: the kernel wraps around instead of being cut at that boundary.
    length_y: the averaged-over (periodic) y length; fields are per unit volume.
    """

    x_lo: float
    x_hi: float
    z_lo: float
    z_hi: float
    nx: int
    nz: int
    length_y: float
    periodic_x: bool = False
    periodic_z: bool = False

    def __post_init__(self):
        if self.nx < 2 or self.nz < 2:
            raise ValueError(f"grid must have at least 2 x 2 cells, got {self.nx} x {self.nz}")
        if not (self.x_hi > self.x_lo and self.z_hi > self.z_lo):
            raise ValueError(f"empty grid domain x [{self.x_lo}, {self.x_hi}], z [{self.z_lo}, {self.z_hi}]")
        if not self.length_y > 0:
            raise ValueError(f"periodic y length must be > 0, got {self.length_y}")

    @property
    def dx(self) -> float:
        return (self.x_hi - self.x_lo) / self.nx

    @property
    def dz(self) -> float:
        return (self.z_hi - self.z_lo) / self.nz

    @property
    def x(self) -> np.ndarray:
        """Cell centres in x (nx)."""
        return self.x_lo + (np.arange(self.nx) + 0.5) * self.dx

    @property
    def z(self) -> np.ndarray:
        """Cell centres in z (nz)."""
        return self.z_lo + (np.arange(self.nz) + 0.5) * self.dz

    @property
    def cell_volume(self) -> float:
        """Volume of one cell: dx * dz * L_y."""
        return self.dx * self.dz * self.length_y
