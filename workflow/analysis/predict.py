# SPDX-License-Identifier: GPL-2.0-or-later
"""Pick the cheapest modelling tier whose measured error is within a tolerance ("model only
what a scene requires").  Works on a study.json (workflow.analysis.study)."""
from __future__ import annotations

import math

from workflow.analysis.study import QUANTITIES
from workflow.errors import UserError

AGAINST = {"reference": "error_ref", "dem": "error_dem"}


def predict(study: dict, tolerance: float, quantity: str = "x_c", against: str = "reference") -> dict:
    """The cheapest tier with error[quantity] <= tolerance (ties: the smaller error).

    Returns {"tier", "wall_s", "error", "quantity", "against", "tolerance", "reason",
    "rejected": [{"tier", "wall_s", "error", "why"}]}; "tier" is None when no tier qualifies.
    """
    if quantity not in QUANTITIES:
        raise UserError(f"--quantity must be one of {', '.join(QUANTITIES)}, got {quantity!r}"
                        + (" (a DEM score: give --dem-settings FILE, or make the study with "
                           "`wetshear study RUN --dem-settings FILE`)" if "dem_settings" not in study else ""))
    if against not in AGAINST:
        raise UserError(f"--against must be one of {', '.join(AGAINST)}, got {against!r}")
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise UserError(f"--tolerance must be a finite number >= 0, got {tolerance!r}")
    tiers = study.get("tiers")
    if not isinstance(tiers, list) or not tiers:
        raise UserError("study: field 'tiers' missing or empty")
    key = AGAINST[against]
    scored, rejected = [], []
    for t in tiers:
        try:
            err = float(t[key][quantity])
            wall = float(t["wall_s"])
            name = t["tier"]
        except (KeyError, TypeError, ValueError):
            raise UserError(f"study: tier {t.get('tier', '?')!r} lacks {key}.{quantity} or wall_s") from None
        if not math.isfinite(err) or not math.isfinite(wall):
            rejected.append({"tier": name, "wall_s": wall, "error": err, "why": "not measured"})
        elif err > tolerance:
            rejected.append({"tier": name, "wall_s": wall, "error": err, "why": f"error {err:.3g} > {tolerance:g}"})
        else:
            scored.append((wall, err, name))
    scored.sort()
    out = {"quantity": quantity, "against": against, "tolerance": tolerance, "rejected": rejected}
    ref_name = study.get("reference", "the finest continuum tier") if against == "reference" else "the DEM"
    if not scored:
        best = min((r for r in rejected if math.isfinite(r["error"])), key=lambda r: r["error"], default=None)
        out.update(tier=None, wall_s=None, error=None,
                   reason=f"no tier reaches {quantity} error <= {tolerance:g} against {ref_name}"
                          + (f"; the most accurate is {best['tier']} ({best['error']:.3g})" if best else ""))
        return out
    wall, err, name = scored[0]
    cheaper = [r for r in rejected if r["wall_s"] < wall]
    out.update(tier=name, wall_s=wall, error=err,
               reason=f"{name} is the cheapest tier ({wall:.3g} s) with {quantity} error {err:.3g} <= {tolerance:g} "
                      f"against {ref_name}"
                      + (f"; cheaper tiers miss it: " + ", ".join(f"{r['tier']} ({r['why']})" for r in cheaper)
                         if cheaper else "; no cheaper tier was measured"))
    return out


def predict_dem_setting(doc: dict, tolerance: float, quantity: str = "C_liq", where: str = "dem-settings") -> dict:
    """The cheapest DEM setting of a dem_settings.json (workflow.analysis.dem_settings) whose
    estimated relative difference in ``quantity`` from the finest settings is <= tolerance."""
    from workflow.analysis.dem_settings import choose, validate

    return choose(validate(doc, where), tolerance, quantity)
