# SPDX-License-Identifier: GPL-2.0-or-later
"""Features of liquid profiles Q(x) (docs/model.md §2): x_c (4.1), phi (4.2), v_c, eta.

All functions act over the last axis of Q (cell centres x, uniform spacing), so a (nt, nz, nx)
stack gives (nt, nz) features.
"""
from __future__ import annotations

import numpy as np


def _excess(Q, Q0, eps):
    return np.clip(np.asarray(Q, dtype=float) - (1.0 + eps) * Q0, 0.0, None)


def _dx(x):
    x = np.asarray(x, dtype=float)
    return float(x[1] - x[0]) if x.size > 1 else 1.0


def accumulated_liquid(x, Q, Q0, eps: float = 0.0):
    """phi = int max(Q - (1+eps) Q0, 0) dx over the last axis (4.2); eps: noise margin."""
    return _excess(Q, Q0, eps).sum(axis=-1) * _dx(x)


def peak_location(x, Q, Q0, eps: float = 0.0):
    """x_c = int x Qt dx / int Qt dx, Qt = max(Q - (1+eps) Q0, 0) (4.1); nan where Qt = 0."""
    x = np.asarray(x, dtype=float)
    Qt = _excess(Q, Q0, eps)
    den = Qt.sum(axis=-1)
    num = (Qt * x).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def peak_velocity(t, x_c):
    """v_c = dx_c/dt by (second-order, non-uniform) central differencing of a trajectory."""
    t = np.asarray(t, dtype=float)
    x_c = np.asarray(x_c, dtype=float)
    if t.size < 2:
        raise ValueError("peak_velocity needs at least two times")
    return np.gradient(x_c, t, axis=0)


def eta(phi_split_after, phi_before):
    """eta = (phi_split(t + Dt) - phi_simp(t)) / phi_simp(t) (drift: > 0; diffusion: can be < 0)."""
    phi_before = np.asarray(phi_before, dtype=float)
    return (np.asarray(phi_split_after, dtype=float) - phi_before) / phi_before


def _number(v) -> float | None:
    """A JSON-able float: NaN and infinities become None."""
    v = float(v)
    return v if np.isfinite(v) else None


def feature_rows(x, Q, Q0, times, *, z=None, W=None) -> list[dict]:
    """One record per time of the profiles Q (nt, nx) at one height: {"t", "z", "W", "x_c"
    (4.1), "phi" (4.2)}, NaN as None (the feature tables of `wetshear continuum` and
    `wetshear analytic`)."""
    xc = peak_location(x, Q, Q0)
    phi = accumulated_liquid(x, Q, Q0)
    return [dict(t=float(t), z=None if z is None else float(z), W=None if W is None else float(W),
                 x_c=_number(xc[i]), phi=_number(phi[i])) for i, t in enumerate(times)]
