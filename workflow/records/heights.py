# SPDX-License-Identifier: GPL-2.0-or-later
"""The height keys of the records: every spelling written once.  Heights are non-dimensional
(z / d_p from the floor).  The three spellings are three file formats and stay as shipped:

- ``row_key(3.58)`` -> 'z=3.58': a grid row of the fields (2 decimals; metrics.json's x_c, phi
  and profile errors, the Peclet numbers, the xc estimator's rows);
- ``paper_key(3.6)`` -> 'z=3.6': one of the paper's heights (``%g``; the paper comparison and the
  forecast trade);
- ``score_key(3.6)`` -> 'z3.6': the height suffix of a DEM score's name (1 decimal; drain curves,
  ``drain_late_z3.6``, the sweep's ``W_z3.6``).
"""
from __future__ import annotations


def row_key(z: float) -> str:
    """'z=3.60': the key of a grid row's height (2 decimals)."""
    return f"z={z:.2f}"


def paper_key(z: float) -> str:
    """'z=3.6': the key of a paper height (``%g``)."""
    return f"z={z:g}"


def score_key(z: float) -> str:
    """'z3.6': the height suffix of a DEM score's name (1 decimal)."""
    return f"z{z:.1f}"

