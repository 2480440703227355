# SPDX-License-Identifier: GPL-2.0-or-later
"""Checks of every value that enters the coarse-grained fields.

A NaN or a negative volume does not stop the kernel sums: one NaN film volume makes every
cell of its window NaN, a negative bridge volume gives negative Q, a NaN or far-away
position silently drops its particle.  So each snapshot is checked when its rows are
parsed, before its sums (vectorised: one mask per column, no loop over particles), and a
bad value is a :class:`DumpFormatError` naming the file, the timestep, the line and the
column (docs/coarse_graining.md, "Checks").  Rules:

- every value used is finite;
- radius / diameter, mass / density, film volume, bridge share and bridge volume V_b are
  >= 0 (m, kg, kg/m^3, m^3), round-off below zero (ROUNDOFF_RTOL) aside;
- ids and types are integers;
- a position (x / xu / xs, y ..., z ...; both bridge ends) lies inside the box of its
  snapshot up to the periodic wrap: along a periodic axis any finite value (the fields
  wrap it into the box), along a non-periodic one inside [lo, hi] to within ``pos_tol``
  (m): LIGGGHTS drops an atom that left a fixed boundary only at re-neighbouring, so a
  centre can be up to half the neighbour skin outside; ``pos_tol`` is the largest
  particle diameter of the first snapshot (a skin is shorter).

The window totals are checked too (:func:`conservation_error`): the kernel conserves the
liquid exactly, so the integral of Q over the grid must equal the dumps' liquid of the
particles in the grid to round-off, and both must be finite.
"""
from __future__ import annotations

import math

import numpy as np

from coarse_grain.dump_reader import DumpFormatError, Snapshot

# |int Q dV - liquid| / liquid above this is an error: the kernel conserves to round-off
CONSERVATION_RTOL = 1e-6
_AXES = "xyz"


def _raise_first(snap: Snapshot, bad: list[tuple[str, np.ndarray, str]]) -> None:
    """bad: (column, mask of bad rows, the rule broken); raise for the first bad row in the file."""
    first = None
    for name, mask, what in bad:
        rows = np.flatnonzero(mask)
        if rows.size and (first is None or rows[0] < first[0]):
            first = (int(rows[0]), name, what, int(rows.size))
    if first is None:
        return
    row, name, rule, count = first
    col = snap.columns.index(name)
    value = float(snap.data[row, col])
    more = f" ({count} bad rows in this column)" if count > 1 else ""
    raise DumpFormatError(f"{snap.row_where(row)}, column {col + 1} '{name}' = {value!r}: {rule}{more}")


#: a value this far below zero, relative to the largest magnitude in its column, counts as zero:
#: the plugin's film bookkeeping leaves round-off such as -1.3e-26 m^3 beside films of 6.4e-11 m^3
#: (demo scene, 218 atoms of one snapshot); a real negative value is many orders larger
ROUNDOFF_RTOL = 1e-12


def _magnitude(v: np.ndarray) -> float:
    finite = np.isfinite(v)
    return float(np.max(np.abs(v[finite]))) if finite.any() else 0.0


def _nonneg(v: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Mask of values below zero beyond round-off of ``scale`` (default: the column's own
    largest magnitude), NaN included."""
    scale = _magnitude(v) if scale is None else scale
    return ~(v >= -ROUNDOFF_RTOL * scale)


def _is_liquid(name: str) -> bool:
    return name.startswith("f_liquid")


def _not_finite(v: np.ndarray) -> np.ndarray:
    return ~np.isfinite(v)


def _not_integer(v: np.ndarray) -> np.ndarray:
    return ~np.isfinite(v) | (v != np.round(v))


def _outside(snap: Snapshot, axis: int, name: str, v: np.ndarray, tol: float) -> tuple[np.ndarray, str]:
    """Mask of coordinates outside the box (beyond tol; any finite value along a periodic
    axis) along ``axis``, and the rule's text."""
    lo, hi = snap.box[axis]
    length = hi - lo
    eps = tol + 1e-9 * abs(length)
    if snap.periodic[axis]:
        return _not_finite(v), "must be finite"
    where = f"inside the box along {_AXES[axis]}"
    if name.endswith("s"):  # scaled: 0..1 across the box
        lo_s, hi_s = -eps / length, 1.0 + eps / length
        return ~((v >= lo_s) & (v <= hi_s)), f"must lie {where}, 0..1 scaled (to within {eps / length:.3g})"
    return ~((v >= lo - eps) & (v <= hi + eps)), f"must lie {where}, [{lo:g}, {hi:g}] (to within {eps:.3g})"


def coordinate_column(snap: Snapshot, axis: int) -> str | None:
    """The column holding positions along ``axis``: x, else xu (unwrapped), else xs (scaled)."""
    name = _AXES[axis]
    for cand in (name, name + "u", name + "s"):
        if snap.has(cand):
            return cand
    return None


def position_tolerance(radius: np.ndarray) -> float:
    """How far outside the box a centre may lie: the largest diameter (m; 0 if none)."""
    return float(2.0 * radius.max()) if radius.size else 0.0


def check_atom_values(snap: Snapshot, columns: dict[str, str], integer_columns: tuple[str, ...] = ()) -> None:
    """Check the per-atom values used, positions aside (see :func:`check_positions`).

    columns: column name -> rule, "finite", "nonneg" or "positive" (the columns present that the fields
    use: vy, radius or diameter, mass or density, film, share); integer_columns: id / type
    when used.  A snapshot with 0 atoms is an error.
    """
    if snap.n == 0:
        raise DumpFormatError(f"{snap.where()}: 0 atoms in this snapshot (a dump of the particles must hold some)")
    data = snap.data
    index = {name: k for k, name in enumerate(snap.columns)}
    bad = []
    # the liquid columns share one scale: when every film has gone into bridges at the first
    # step of the shear, the films hold only round-off (-1.3e-26 m^3, tiny seed 4) and the
    # bridge shares carry the magnitude
    liquid_scale = max([_magnitude(data[:, index[n]]) for n in columns if _is_liquid(n)] or [0.0])
    for name, rule in columns.items():
        v = data[:, index[name]]
        scale = liquid_scale if _is_liquid(name) else None
        if rule == "positive":        # a particle's size and mass: a zero one is no particle
            bad.append((name, ~(np.isfinite(v) & (v > 0)), "must be finite and > 0"))
        else:
            bad.append((name, _nonneg(v, scale), "must be finite and >= 0") if rule == "nonneg"
                       else (name, _not_finite(v), "must be finite"))
    for name in integer_columns:
        bad.append((name, _not_integer(data[:, index[name]]), "must be an integer"))
    _raise_first(snap, bad)


def check_positions(snap: Snapshot, pos_tol: float) -> None:
    """Atom positions (x, y, z or their u/s forms, those present) inside the box up to the
    periodic wrap, to within pos_tol (m) along non-periodic axes."""
    data = snap.data
    bad = []
    for axis in range(3):
        name = coordinate_column(snap, axis)
        if name is not None:
            mask, what = _outside(snap, axis, name, data[:, snap.columns.index(name)], pos_tol)
            bad.append((name, mask, what))
    _raise_first(snap, bad)


def check_bridge_values(snap: Snapshot, columns: dict[str, int], pos_tol: float | None) -> None:
    """Bridge rows: positions finite and in the box up to the wrap (to pos_tol; None: finite only), ids
    integers, V_b finite and >= 0.  columns: key (xi ... vb) -> 0-based column."""
    data = snap.data
    bad = []
    for key, k in columns.items():
        name, v = snap.columns[k], data[:, k]
        if key == "vb":
            bad.append((name, _nonneg(v), "a bridge volume must be finite and >= 0"))
        elif key in ("idi", "idj"):
            bad.append((name, _not_integer(v), "an atom id must be an integer"))
        elif pos_tol is None:
            bad.append((name, _not_finite(v), "must be finite"))
        else:
            mask, what = _outside(snap, _AXES.index(key[0]), "", v, pos_tol)
            bad.append((name, mask, what))
    _raise_first(snap, bad)


def conservation_error(q_integral: float, liquid: float, where: str, total: float | None = None) -> float:
    """|int Q dV - liquid| / liquid of one window (m^3; 0 when both are 0).

    liquid: the dumps' liquid of the particles (and bridge points) in the grid; total: the
    dumps' whole liquid.  An error when any is not finite, when the integral is zero and
    liquid or total is not (or the reverse), or when integral and liquid differ beyond
    round-off (CONSERVATION_RTOL)."""
    vals = f"integral of Q = {q_integral!r} m^3, the dumps' liquid in the grid = {liquid!r} m^3" + \
        (f" (of {total!r} m^3 in all)" if total is not None else "")
    if not all(math.isfinite(v) for v in (q_integral, liquid, 0.0 if total is None else total)):
        raise DumpFormatError(f"{where}: {vals}: a non-finite value reached the fields")
    if q_integral == 0.0 and liquid == 0.0 and not total:
        return 0.0
    if q_integral == 0.0 or liquid == 0.0:
        raise DumpFormatError(f"{where}: {vals}: one is zero, the other is not")
    rel = abs(q_integral - liquid) / abs(liquid)
    if not rel <= CONSERVATION_RTOL:
        raise DumpFormatError(f"{where}: {vals}: they differ by {rel:.2e} (> {CONSERVATION_RTOL:g}), "
                              "the liquid is not conserved")
    return rel
