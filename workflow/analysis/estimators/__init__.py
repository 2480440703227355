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

import time

from workflow.errors import UserError

NAMES = ("field", "drain", "xc", "micro")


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
    from workflow.analysis.estimators import drain, field, micro, xc
    from workflow.analysis.estimators.result import Unavailable

    mods = {"field": field, "drain": drain, "xc": xc, "micro": micro}
    done, missing = {}, {}
    for name in names:
        t0 = time.perf_counter()
        try:
            res = mods[name].estimate(ctx)
        except Unavailable as exc:
            if name in required:
                raise UserError(str(exc)) from None
            missing[name] = str(exc)
            continue
        res.extras["wall_s"] = time.perf_counter() - t0
        done[name] = res
    return done, missing
