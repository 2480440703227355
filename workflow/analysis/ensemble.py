# SPDX-License-Identifier: GPL-2.0-or-later
"""Seed ensembles of C_liq (issue 12, section 3; docs/workflow.md "Seeds and ensembles").

``aggregate({run: calibration.json dict})`` (the content of workflow.records.EnsembleRecord): per estimator (field, drain, xc, micro) the per-run
C_liq* and fit errors, and over the runs the mean, the standard error of the mean (std/sqrt(n)),
the sample std (ddof = 1) and the min and max - the run-to-run spread beside the per-run fit
errors.  All C_liq* non-dimensional, paper convention of (2.2).
"""
from __future__ import annotations

import numpy as np

from workflow.analysis.estimators import NAMES       # the registry: one list of names
from workflow.errors import UserError
from workflow.records import EnsembleRecord, EstimatorSpread



def run_seed(run_dir, name: str, seed_of_name: int | None = None) -> tuple[int, int | None]:
    """(insertion seed, MPI ranks or None) of a run: dem/run.json's seed (else complete.json's),
    else ``seed_of_name`` (the N of SCENE-sN given by --seeds: `dem run --seed N` names its run so);
    UserError when none tells it."""
    from workflow import layout
    from workflow.records import CompletionRecord, RunRecord

    seed = ranks = None
    if layout.dem_complete(run_dir).is_file():
        done = CompletionRecord.from_json(layout.dem_complete(run_dir))
        seed, ranks = done.seed, done.ranks
    if layout.run_json(run_dir).is_file():
        seed = RunRecord.from_json(layout.run_json(run_dir)).seed or seed
    if seed is None:
        seed = seed_of_name
    if seed is None:
        raise UserError(f"run {name}: its seed is unknown ({layout.run_json(run_dir)} missing or without a seed): an "
                        "ensemble counts each seed once, so every run must say its seed")
    return int(seed), ranks


def check_distinct_seeds(seeds: dict) -> None:
    """UserError when two runs of ``seeds`` ({run name: (seed, ranks)}) have one seed: they are one
    realisation of the particle insertion (on other ranks the trajectory differs, but the bed is
    the same), which an ensemble over seeds counts once (docs/workflow.md, "Seeds and ensembles")."""
    first = {}
    for name, (seed, ranks) in seeds.items():
        if seed in first:
            other, other_ranks = first[seed]
            how = (f" (on {other_ranks} and {ranks} ranks: another trajectory of the same insertion)"
                   if None not in (ranks, other_ranks) and ranks != other_ranks else "")
            raise UserError(f"runs {other} and {name} are both seed {seed}{how}: an ensemble counts each seed once; "
                            f"give one of them (drop {name} from --extra or --seeds)")
        first[seed] = (name, ranks)


def aggregate(cals: dict) -> dict:
    """The ensemble.json content of ``cals`` ({run name: calibration.json dict}, >= 1 run)."""
    if not cals:
        raise UserError("ensemble: no calibrated runs to aggregate")
    out = {}
    for name in NAMES:
        runs = [r for r, c in cals.items() if name in c.get("estimators", {})]
        if not runs:
            continue
        c = np.array([float(cals[r]["estimators"][name]["C_liq"]) for r in runs])
        e = np.array([float(cals[r]["estimators"][name].get("C_liq_err", np.nan)) for r in runs])
        n = c.size
        std = float(c.std(ddof=1)) if n > 1 else float("nan")
        out[name] = EstimatorSpread(runs=runs, C_liq=c.tolist(), C_liq_err=e.tolist(), n=n,
                                    mean=float(c.mean()), sem=std / np.sqrt(n) if n > 1 else float("nan"),
                                    std=std, min=float(c.min()), max=float(c.max()),
                                    rel_std=std / float(c.mean()) if n > 1 else float("nan"),
                                    mean_fit_err=float(np.nanmean(e)) if np.isfinite(e).any() else float("nan"))
    return EnsembleRecord(convention="paper", units="C_liq* non-dimensional (C_liq / d_p^2)",
                          runs=list(cals), estimators=out).to_json()


def spread_text(ens: dict, name: str) -> str:
    """'0.041 +- 0.004 (std 0.007 over 4 seeds)' for estimator ``name``, '' when absent."""
    e = ens.get("estimators", {}).get(name)
    if not e:
        return ""
    if e["n"] < 2:
        return f"{e['mean']:.3g} (1 run)"
    return f"{e['mean']:.3g} +- {e['sem']:.2g} (std {e['std']:.2g} over {e['n']} seeds)"


def load_ensemble(runs_root, scene: str) -> dict | None:
    """ensemble.json of a scene's seed runs (layout.ensemble_file: the base scene, a -sN suffix
    dropped) under ``runs_root``, checked by its record, or None when there is none."""
    from workflow import layout

    if not layout.base_scene(scene):
        return None
    p = layout.ensemble_file(scene, runs_root)
    return EnsembleRecord.from_json(p).to_json() if p.is_file() else None
