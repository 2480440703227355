# SPDX-License-Identifier: GPL-2.0-or-later
"""A law's parameters besides C_liq, fitted by the profile of the field misfit (docs/workflow.md,
"Transport laws").

For each free parameter v of the law (one at a time: every law of continuum.laws has at most one)
the field estimator's residual (workflow.analysis.estimators.field) is evaluated with the law's
set-up at every value of the parameter's declared scan (ParamSpec.scan), C refitted at each; the
one fit engine (estimators.fitting.fit_profile) gives v, C and their errors and correlation from a
bootstrap of the windows, and says when v is not determined by the windows given.  C here is in
the set-up's convention; ``to_paper`` converts it.
"""
from __future__ import annotations

from continuum import laws
from workflow.analysis.continuum_setup import build_setup
from workflow.analysis.estimators import field as field_estimator
from workflow.analysis.estimators.fitting import fit_profile
from workflow.analysis.estimators.model import build_context
from workflow.errors import UserError


def profile_parameter(dem, run_dir, *, law: str, name: str, fixed: dict, law_data, setup_kw: dict, ctx_kw: dict,
                      n_boot: int) -> dict:
    """fit_profile's result for parameter ``name`` of ``law`` (the other parameters ``fixed``), with
    C in the paper's convention ("C_paper", "C_best_paper", "C_err_paper")."""
    lw = laws.get(law)
    spec = {s.name: s for s in lw.specs()}.get(name)
    if spec is None or name == "C_liq":
        raise UserError(f"law {law}: no parameter {name} to fit (its parameters: {', '.join(lw.shape_names()) or 'none'})")
    k = [None]

    def residual_at(v):
        setup = build_setup(dem, law=law, law_params={**fixed, name: v}, law_data=law_data, **setup_kw)
        ctx = build_context(dem, run_dir, setup, **ctx_kw)
        k[0] = ctx.to_paper
        return field_estimator.residual_fn(ctx)

    out = fit_profile(residual_at, spec.scan, name=name, c_lo=ctx_kw["c_lo"], c_hi=ctx_kw["c_hi"], n_boot=n_boot)
    to_paper = k[0]
    out["C_paper"] = [c * to_paper for c in out["C"]]
    for key in ("C_best", "C_err"):
        out[key + "_paper"] = None if out[key] is None else out[key] * to_paper
    out["unit"] = spec.unit
    fit = out.pop("fit")
    out["rms_residual_Q0"] = None if fit is None else fit.rms_residual
    return out


def summary(prof: dict) -> dict:
    """calibration.json's law_fit entry of one parameter."""
    return {"value": prof["v"], "err": prof["v_err"], "unit": prof["unit"], "correlation_with_C": prof["correlation"],
            "determined": prof["determined"], "why": prof["why"],
            "profile": {"values": prof["values"], "C_liq": prof["C_paper"], "rss": prof["rss"],
                        "bootstrap_samples": prof["bootstrap_samples"],
                        "interval_16_84": prof.get("v_interval_16_84")}}


def refuse_undetermined(law: str, name: str, prof: dict, what: str) -> None:
    if not prof["determined"]:
        raise UserError(f"law {law}: parameter {name} is not determined by {what}: {prof['why']}; "
                        f"fix it with --param {name}=VALUE or choose a law without it")
