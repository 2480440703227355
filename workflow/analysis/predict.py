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


# ---- the forecast trade (forecast.json of `wetshear forecast-trade`), checked before it is read -------
#: a field's type: "num" (a number), "num?" (a number or null), "str", "bool", "list", "dict";
#: {"key": spec, "key?": spec} a dict with those keys (optional with "?"); ("dictof", spec) a dict
#: of any keys whose values are spec; ("listof", spec) a list of spec
_ROUTES = ("dictof", ("dictof", "num?"))           # estimator -> T -> worst error (or null)
_COST = {"particle_steps": "num", "wall_s": "num", "shear_s": "num"}
TRADE_FIELDS = {
    "x_c_error": _ROUTES, "cross_seed": _ROUTES, "cost": ("dictof", ("dictof", _COST)),
    "by_law?": ("dictof", {"x_c_error": _ROUTES, "cross_seed": _ROUTES}),
    "forecasts?": ("listof", {"estimator": "str", "band": "str", "whole_run": "bool", "kind": "str", "T_s": "num?",
                              "law?": "str", "drain_mean_abs_error?": "num?"}),
    "cheap_cell?": ("listof", {"resolved": "bool", "calibrated_on": "str", "estimator": "str",
                               "x_c_error_worst?": "num", "drain_mean_abs_error?": "num?", "dem_cost?": _COST}),
    "seed_spread?": ("dictof", "num?"),
}
#: what the report's section and figure read beyond the choice (workflow/report/forecast_section.py)
REPORT_FIELDS = {
    **TRADE_FIELDS, "estimators": ("listof", "str"), "vs_mean": _ROUTES, "seeds": "list", "runs": ("listof", "str"),
    "whole_run": ("listof", {"calibrated_on": "str", "T_s": "num", "x_c_error": ("dictof", "num?"),
                             "dem_cost": _COST, "kind?": "str"}),
    "figure": {"target": "str", "t_star": ("listof", "num?"), "x_c_dem": ("dictof", ("listof", "num?")),
               "D_dem": ("listof", "num?"), "whole_run_T_s": "num",
               "forecasts": ("dictof", {"x_c": ("dictof", ("listof", "num?")), "D": ("listof", "num?")})},
    "choice?": "dict",
}


def _bad(where: str, path: str, what: str) -> UserError:
    return UserError(f"{where}: field '{path}' {what}: not a forecast trade as `wetshear forecast-trade` "
                     "writes it; make it again")


def _check(value, spec, where: str, path: str) -> None:
    kinds = {"num": (int, float), "str": str, "bool": bool, "list": list, "dict": dict}
    if isinstance(spec, str):
        if spec == "num?" and value is None:
            return
        kind = spec.rstrip("?")
        ok = isinstance(value, kinds[kind]) and not (kind == "num" and isinstance(value, bool))
        if not ok:
            raise _bad(where, path, f"is {value!r:.60}, not {'a number' if kind == 'num' else 'a ' + kind}")
        return
    if isinstance(spec, dict):
        if not isinstance(value, dict):
            raise _bad(where, path, f"is {value!r:.60}, not an object")
        for key, sub in spec.items():
            name = key.rstrip("?")
            if name not in value:
                if key.endswith("?"):
                    continue
                raise _bad(where, f"{path}.{name}" if path else name, "missing")
            _check(value[name], sub, where, f"{path}.{name}" if path else name)
        return
    form, sub = spec
    if form == "dictof":
        if not isinstance(value, dict):
            raise _bad(where, path, f"is {value!r:.60}, not an object")
        for k, v in value.items():
            _check(v, sub, where, f"{path}.{k}")
    else:
        if not isinstance(value, list):
            raise _bad(where, path, f"is {value!r:.60}, not a list")
        for i, v in enumerate(value):
            _check(v, sub, where, f"{path}[{i}]")


def check_trade(doc, where: str, report: bool = False) -> dict:
    """UserError naming the first field of a forecast trade ``doc`` (forecast.json) that is missing
    or of the wrong type, of those `predict --quantity forecast` reads (``report``: and the report's
    section "How much DEM is enough"); returns ``doc``."""
    if not isinstance(doc, dict):
        raise UserError(f"{where}: a JSON object expected, found {type(doc).__name__}; not a forecast trade")
    _check(doc, REPORT_FIELDS if report else TRADE_FIELDS, where, "")
    if report:
        for e in doc["estimators"]:
            for key in ("x_c_error", "cross_seed", "vs_mean"):
                if e not in doc[key]:
                    raise _bad(where, f"{key}.{e}", f"missing (the estimator {e!r} of 'estimators')")
        if not doc["estimators"]:
            raise _bad(where, "estimators", "is empty")
    return doc

