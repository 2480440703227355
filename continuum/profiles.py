# SPDX-License-Identifier: GPL-2.0-or-later
"""Shear-band profiles of the split-bottom cell (non-dimensional, docs/model.md §2).

Lengths in particle diameters d_p, time in 1/gdot_c^s, velocities in d_p gdot_c^s.
"""
from __future__ import annotations

import numpy as np

# Paper defaults (docs/model.md §2).
V_PAPER = 22.73
W_TOP = 4.0
H_FILL = 8.0
ALPHA = 0.88
W_MIN = 1.5
HALF_WIDTH = 30.0
C_LIQ = 3.099
Q0_PAPER = 6.9e-3
#: the paper's comparison heights z = 3.6 and 5.4 (docs/model.md §5) as fractions of its fill height H_FILL
COMPARISON_HEIGHT_FRACTIONS = (0.45, 0.675)

#: prefactor k of gdot = k (V/W) exp(-(x/W)^2) for each convention (2.2)
PREFACTORS = {
    "paper": np.sqrt(2.0 / np.pi),  # reproduces 0.36 1/s and gdot_max = 12.089 (docs/model.md §6)
    "erf": 1.0 / np.sqrt(np.pi),    # d/dx [(V/2) erf(x/W)]
}


def prefactor(convention: str) -> float:
    """Prefactor k of the shear-rate profile for ``convention`` ("paper" or "erf")."""
    try:
        return float(PREFACTORS[convention])
    except KeyError:
        raise ValueError(f"unknown shear-rate convention {convention!r} (use 'paper' or 'erf')") from None


def band_width(z, W_top: float = W_TOP, H: float = H_FILL, alpha: float = ALPHA,
               W_min: float = W_MIN) -> np.ndarray:
    """Shear-band width W(z) = W_top [1 - (1 - z/H)^2]^alpha (2.1), floored at W_min.

    z in d_p (0 = bottom, H = free surface). The floor W >= W_min (default 1.5, inferred
    from the paper's gdot_max = 12.089) removes the singularity of gdot at z = 0.
    """
    z = np.asarray(z, dtype=float)
    s = np.clip(1.0 - (1.0 - z / H) ** 2, 0.0, None)
    return np.maximum(W_top * s ** alpha, W_min)


def shear_rate(x, W, V: float = V_PAPER, convention: str = "paper") -> np.ndarray:
    """Shear rate gdot(x) = k (V/W) exp(-(x/W)^2) (2.2); x and W broadcast (units gdot_c^s)."""
    x = np.asarray(x, dtype=float)
    W = np.asarray(W, dtype=float)
    return prefactor(convention) * (V / W) * np.exp(-(x / W) ** 2)


def shear_rate_2d(x, z, V: float = V_PAPER, W_top: float = W_TOP, H: float = H_FILL,
                  alpha: float = ALPHA, W_min: float = W_MIN, convention: str = "paper") -> np.ndarray:
    """gdot on the tensor grid (len(z), len(x)) with W = W(z) of (2.1)."""
    W = band_width(np.asarray(z, dtype=float), W_top, H, alpha, W_min)
    return shear_rate(np.asarray(x, dtype=float)[None, :], W[:, None], V, convention)


def gdot_max(W_min: float = W_MIN, V: float = V_PAPER, convention: str = "paper") -> float:
    """Largest shear rate: at x = 0 where W = W_min (= 12.089 for the paper values)."""
    return float(prefactor(convention) * V / W_min)


def reference_shear_rate(V_si: float, W_top_si: float) -> float:
    """Time scale gdot_c^s = sqrt(2/pi) (V/W_top) exp(-3/2) in 1/s (SI inputs, docs/model.md §2;
    0.360 1/s for V = 0.018 m/s, W_top = 8.9 mm).

    This is the shear rate at x_c^0 = sqrt(1.5) W_top (the initial peak near the surface).
    """
    return float(np.sqrt(2.0 / np.pi) * (V_si / W_top_si) * np.exp(-1.5))


def initial_peak_location(W) -> np.ndarray:
    """x_c^0 = sqrt(1.5) W: argmax of d2 gdot/dx2, where the first peak forms (docs/model.md §2)."""
    return np.sqrt(1.5) * np.asarray(W, dtype=float)


def cfl_number(C_liq: float, gdot_max_value: float, dt: float, h: float) -> float:
    """Appendix-C CFL = C_liq gdot_max dt / h^2 (must stay <= 1 for the paper's scheme)."""
    return float(C_liq * gdot_max_value * dt / h ** 2)
