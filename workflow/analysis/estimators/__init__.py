# SPDX-License-Identifier: GPL-2.0-or-later
"""Four estimators of C_liq side by side (issue 12 of the project; docs/workflow.md, "C_liq estimators").

- field: the kernel-consistent least-squares fit of the whole coarse-grained field (default);
- drain: the band-centre liquid D(t) fitted with the kernel-consistent continuum;
- xc:    the paper's procedure, C fitted to x_c(t) at 0.45 H and 0.675 H (ill-conditioned);
- micro: rupture hops + particle self-diffusion from the burst dumps (no continuum model).

Each returns an estimators.result.EstimatorResult (C_liq in the paper's convention, its error,
the conditioning entries, extras); ``run`` evaluates a list of them on one shared
estimators.model.Context (the continuum is solved once per scale of W(z)).
"""
from __future__ import annotations

import importlib
import time
from dataclasses import dataclass

from workflow.errors import UserError


@dataclass(frozen=True)
class Estimator:
    """One C_liq estimator: the module that implements it and what it needs.

    The contract of ``module.estimate(ctx) -> EstimatorResult`` (as scipy's ``_ivp`` documents
    its solvers): ``ctx`` is an estimators.model.Context (the DEM data in model units, the
    continuum set-up, the search bounds ctx.c_lo / ctx.c_hi, ctx.n_boot bootstrap samples and
    ctx.model(factor) for the kernel-consistent prediction with W(z) scaled by ``factor``).  It
    returns C_liq* in the paper's convention (docs/model.md eq. (2.2)) with its 1-sigma error, the
    relative change of C under each conditioning perturbation, and its extras (JSON-able); it
    raises estimators.result.Unavailable, with a reason, when the run lacks what it needs; it
    writes no file and keeps no state between calls."""

    name: str
    module: str
    summary: str
    needs_burst: bool = False       # dense burst dumps after the shear (no forecast from a short run)


#: every estimator, in the order of every table and list (docs/workflow.md, "C_liq estimators")
REGISTRY: dict[str, Estimator] = {e.name: e for e in (
    Estimator("field", "workflow.analysis.estimators.field", "the kernel-consistent fit of the whole field"),
    Estimator("drain", "workflow.analysis.estimators.drain", "the band-centre liquid D(t)"),
    Estimator("xc", "workflow.analysis.estimators.xc", "the paper's x_c(t) at 0.45 H and 0.675 H"),
    Estimator("micro", "workflow.analysis.estimators.micro", "rupture hops + self-diffusion from the burst dumps",
              needs_burst=True),
)}
NAMES = tuple(REGISTRY)
#: the estimators that calibrate on CG windows alone (a forecast's first T s)
WINDOW_NAMES = tuple(n for n, e in REGISTRY.items() if not e.needs_burst)


def parse_names(text: str) -> list[str]:
    """'field,drain' -> ['field', 'drain']; 'all' -> NAMES; unknown names: UserError."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if names == ["all"]:
        return list(NAMES)
    bad = [n for n in names if n not in NAMES]
    if bad or not names:
        raise UserError(f"--estimators: unknown estimator(s) {', '.join(bad) or repr(text)} "
                        f"(known: {', '.join(NAMES)})")
    return names


def run(ctx, names, *, required=()) -> tuple[dict, dict]:
    """({name: EstimatorResult}, {name: reason}) for ``names``; an estimator that cannot run
    (estimators.result.Unavailable: micro without burst dumps, ...) is listed with its reason
    unless it is in ``required``."""
    from workflow.analysis.estimators.result import Unavailable

    done, missing = {}, {}
    for name in names:
        t0 = time.perf_counter()
        try:
            res = importlib.import_module(REGISTRY[name].module).estimate(ctx)
        except Unavailable as exc:
            if name in required:
                raise UserError(str(exc)) from None
            missing[name] = str(exc)
            continue
        res.extras["wall_s"] = time.perf_counter() - t0
        done[name] = res
    return done, missing
