# SPDX-License-Identifier: GPL-2.0-or-later
"""The non-dimensional cell and shear-band parameters of a calibrated DEM run (docs/model.md §2).

Shared by the calibration's continuum set-up (continuum_setup.ContinuumSetup) and the
speed-accuracy study's problem (study.Problem): lengths in d_p, velocities in d_p gdot_c^s.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class CellProblem:
    """Half cell x in [0, Lx], z in [0, H]; gdot from (2.2) with the band width W(z) of (2.1)."""

    Q0: float          # initial liquid content (liquid volume per volume)
    V: float           # velocity difference of the two halves
    Lx: float          # half-cell width
    H: float           # filling height (continuum domain top)
    W_top: float       # (2.1) fit: W at the surface
    H_fit: float       # (2.1) fit: height where the band would close
    alpha: float       # (2.1) fit: exponent
    W_min: float       # floor of W (docs/model.md eq. (2.1): the paper's numbers imply 1.5)
    convention: str    # (2.2) prefactor: "paper" or "erf"
