# SPDX-License-Identifier: GPL-2.0-or-later
"""The DEM's speed-accuracy trade: group scored DEM runs by setting, measure the seed spread, and
decide which settings change the results (pure functions on score tables; the scores of one run
come from workflow.analysis.dem_scores; docs/scenes.md, "The DEM's speed-accuracy trade").

- A **setting** is a scene minus its seed, with the rank count as part of it (the same scene on
  1 and on 2 ranks is two settings: their trajectories differ like two seeds).
- The **baseline** is the setting with the most seeds (ties: the cheapest); its seed spread
  (sample std over seeds, standard error) is the yardstick of every score.
- **Axes**: a setting that differs from the baseline in exactly one of the time step
  (``timestep_fraction_tc``), the periodic length (``L_y_dp``) or the rank count lies on that
  axis.  Each axis has a reference, its finest setting: the smallest time step, the longest L_y;
  for the rank count the baseline's.
- For each setting on an axis and each score: diff = mean(setting) - mean(reference),
  sigma = s_seed sqrt(1/n_setting + 1/n_reference) (s_seed: the baseline's seed std, assumed the
  same for every setting; a run whose own fit error, ``SCORE_err``, is larger than s_seed counts
  with its fit error instead), rel = diff / |mean(reference)|; the effect is **within the seed
  spread** (negligible) when |diff| <= 2 sigma (the band in which a pure seed-to-seed
  difference falls 95 % of the time), undetermined when the baseline has fewer than 2 seeds.
- **Error estimate** of a setting for a score (what `wetshear predict --dem-settings` uses): the
  sum over the axes of |rel| against each axis' reference, a setting taking the baseline's rel on
  the axes where it has the baseline's value (first-order additivity of the effects).
- **Cost**: the DEM work in particle-steps (atoms x steps: independent of the machine load); the
  measured wall time (mean over seeds, with the load) breaks ties, e.g. between rank counts.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from workflow.errors import UserError

SCHEMA = "wetshear-dem-settings/1"
#: setting parameter -> axis name; the finest value of each axis: min or max (None: the baseline's)
AXES = {"timestep_fraction_tc": ("dt", "min"), "L_y_dp": ("L_y", "max"), "ranks": ("ranks", None)}
#: parameters that must be equal for two settings to be compared at all
FIXED = ("L_dp", "H_dp", "shear_s", "V_m_s")
#: scalar scores compared between settings (C_liq_<estimator> are added when present)
SCORES = ("W_top", "H", "alpha", "C_liq", "drain_late", "bridge_volume_dp3", "wet_contacts_per_particle",
          "liquid_drift_max_rel")
SIGMA_BAND = 2.0
COST_KEYS = ("particle_steps", "wall_s", "particle_steps_per_s")


def setting_name(params: dict) -> str:
    """'SCENE-npN' (the scene file's name and the rank count)."""
    return f"{params['scene']}-np{int(params['ranks'])}"


def score_keys(runs: Sequence[dict]) -> list[str]:
    """The scalar scores present in every run: SCORES, then drain_late_z* and C_liq_<estimator>."""
    extra = sorted({k for r in runs for k in r if (k.startswith("drain_late_z") or k.startswith("C_liq_"))
                    and not k.endswith("_err") and isinstance(r[k], (int, float))})
    keys = [k for k in SCORES if all(k in r for r in runs)]
    return keys + [k for k in extra if all(k in r for r in runs) and k not in keys]


def spread(values: Sequence[float]) -> dict:
    """mean, sample std (ddof 1; NaN for one value), standard error and n of the finite
    ``values`` (a score a run could not give, NaN or None as read back from JSON, is left out;
    all NaN when none is finite); "values" keeps every run's value."""
    allv = np.asarray([math.nan if x is None else float(x) for x in values], float)
    if allv.size == 0:
        raise ValueError("spread of no values")
    v = allv[np.isfinite(allv)]
    if v.size == 0:
        return {"mean": math.nan, "std": math.nan, "se": math.nan, "n": 0, "values": allv.tolist()}
    std = float(v.std(ddof=1)) if v.size > 1 else float("nan")
    return {"mean": float(v.mean()), "std": std, "se": std / math.sqrt(v.size) if v.size > 1 else float("nan"),
            "n": int(v.size), "values": allv.tolist()}


def group(runs: Sequence[dict]) -> dict[str, dict]:
    """Runs (dicts with "run", "seed", "setting" and scores) grouped by setting name; UserError
    when two runs of one setting disagree on a physics parameter or share a seed."""
    out: dict[str, dict] = {}
    for r in runs:
        params = dict(r["setting"])
        name = setting_name(params)
        g = out.setdefault(name, {"params": params, "runs": [], "seeds": []})
        for k, v in params.items():
            if g["params"].get(k) != v:
                raise UserError(f"run {r['run']}: setting {name} has {k} = {g['params'].get(k)!r} in run "
                                f"{g['runs'][0]} but {v!r} here (a changed scene file?)")
        if r["seed"] in g["seeds"]:
            raise UserError(f"run {r['run']}: setting {name} has seed {r['seed']} twice "
                            f"(also run {g['runs'][g['seeds'].index(r['seed'])]})")
        g["runs"].append(r["run"])
        g["seeds"].append(r["seed"])
    return out


def summarise(runs: Sequence[dict], keys: Sequence[str]) -> dict[str, dict]:
    """Per setting: params, runs, seeds, the spread of every score and the cost."""
    groups = group(runs)
    by_run = {r["run"]: r for r in runs}
    for g in groups.values():
        rs = [by_run[n] for n in g["runs"]]
        g["scores"] = {k: spread([r[k] for r in rs]) for k in keys}
        for k in keys:             # the runs' own (fit) errors, where every run has one
            if all(isinstance(r.get(k + "_err"), (int, float)) and math.isfinite(r[k + "_err"]) for r in rs):
                g["scores"][k]["run_errors"] = [float(r[k + "_err"]) for r in rs]
        g["cost"] = {k: spread([r[k] for r in rs]) for k in COST_KEYS}
        g["cost"]["load_avg_1_5_15"] = [r.get("load_avg_1_5_15") for r in rs]
    return groups


def pick_baseline(settings: dict[str, dict], name: str | None = None) -> str:
    """The named setting, else the one with the most seeds (ties: the least work)."""
    if name is not None:
        if name not in settings:
            raise UserError(f"--baseline {name!r}: no such setting (settings: {', '.join(sorted(settings))})")
        return name
    return min(settings, key=lambda s: (-len(settings[s]["seeds"]),
                                        settings[s]["cost"]["particle_steps"]["mean"], s))


def place_on_axes(settings: dict[str, dict], baseline: str) -> tuple[dict, dict]:
    """(axis of each setting: "baseline", an axis name, or "other (REASON)"; per axis its
    reference setting and members in order of the varied value)."""
    base = settings[baseline]["params"]
    where = {baseline: "baseline"}
    members = {axis: [baseline] for axis, _ in AXES.values()}
    for name, g in settings.items():
        if name == baseline:
            continue
        p = g["params"]
        fixed = [k for k in FIXED if p.get(k) != base.get(k)]
        varied = [k for k in AXES if p.get(k) != base.get(k)]
        if fixed:
            where[name] = f"other ({', '.join(fixed)} differ from {baseline})"
        elif len(varied) != 1:
            where[name] = (f"other ({' and '.join(varied)} differ from {baseline})" if varied
                           else f"other (same parameters as {baseline}, another scene file)")
        else:
            axis = AXES[varied[0]][0]
            where[name] = axis
            members[axis].append(name)
    axes = {}
    for key, (axis, finest) in AXES.items():
        names = sorted(members[axis], key=lambda s: settings[s]["params"][key])
        if len(names) < 2:
            continue
        if finest == "min":
            ref = names[0]
        elif finest == "max":
            ref = names[-1]
        else:
            ref = baseline
        axes[axis] = {"parameter": key, "reference": ref, "settings": names,
                      "values": [settings[s]["params"][key] for s in names]}
    return where, axes


def mean_variance(score: dict, seed_std: float) -> float:
    """Variance of a setting's mean score: each run contributes the larger of the seed variance
    and its own fit variance (``run_errors``, when the score has them), divided by n^2."""
    if score["n"] == 0:                  # no run of the setting gave this score
        return math.nan
    errs = score.get("run_errors") or [0.0] * score["n"]
    return sum(max(seed_std ** 2, e ** 2) for e in errs) / score["n"] ** 2


def compare(settings: dict[str, dict], baseline: str, axes: dict, keys: Sequence[str]) -> dict:
    """Per axis and member setting: diff, rel, sigma, z = diff/sigma and within_seed_spread of
    every score against the axis' reference (module docstring)."""
    seed_std = {k: settings[baseline]["scores"][k]["std"] for k in keys}
    out: dict[str, dict] = {}
    for axis, a in axes.items():
        ref = settings[a["reference"]]
        for name in a["settings"]:
            g = settings[name]
            row = {}
            for k in keys:
                m, r = g["scores"][k]["mean"], ref["scores"][k]["mean"]
                diff = m - r
                sig = 0.0 if name == a["reference"] else math.sqrt(
                    mean_variance(g["scores"][k], seed_std[k]) + mean_variance(ref["scores"][k], seed_std[k]))
                rel = diff / abs(r) if r != 0 else (0.0 if diff == 0 else float("inf"))
                within = None if not math.isfinite(sig) else bool(abs(diff) <= SIGMA_BAND * sig)
                if name == a["reference"]:
                    within = True
                row[k] = {"diff": diff, "rel": rel, "sigma": sig,
                          "z": diff / sig if math.isfinite(sig) and sig > 0 else float("nan"),
                          "within_seed_spread": within}
            out.setdefault(name, {})[axis] = {"reference": a["reference"], "scores": row}
    return out


def error_estimates(settings: dict[str, dict], baseline: str, where: dict, axes: dict, comparisons: dict,
                    keys: Sequence[str]) -> dict:
    """Per setting on an axis (or the baseline) and score: the estimated relative difference from
    the finest setting of every axis (sum over axes of |rel|; the baseline's rel on the axes the
    setting does not vary), the relative seed noise of that estimate (2 sigma / |reference|,
    summed likewise), and both per axis ("axes": {AXIS: {"rel", "noise", "from"}})."""
    out = {}
    for name, axis in where.items():
        if axis.startswith("other"):
            continue
        est = {}
        for k in keys:
            parts = {}
            for ax in axes:
                src = name if ax == axis or name == baseline else baseline
                c = comparisons[src][ax]["scores"][k]
                ref_mean = settings[axes[ax]["reference"]]["scores"][k]["mean"]
                n = SIGMA_BAND * c["sigma"] / abs(ref_mean) if ref_mean else (0.0 if c["sigma"] == 0 else
                                                                              float("inf"))
                parts[ax] = {"rel": abs(c["rel"]), "noise": n, "from": src}
            est[k] = {"rel_error": sum(p["rel"] for p in parts.values()),
                      "rel_noise": sum(p["noise"] for p in parts.values()), "axes": parts}
        out[name] = est
    return out


def build(runs: Sequence[dict], baseline: str | None = None) -> dict:
    """The whole table (the content of dem_settings.json, less provenance) from scored runs."""
    if not runs:
        raise UserError("no runs to score")
    keys = score_keys(runs)
    settings = summarise(runs, keys)
    base = pick_baseline(settings, baseline)
    where, axes = place_on_axes(settings, base)
    comparisons = compare(settings, base, axes, keys)
    for name, g in settings.items():
        g["axis"] = where[name]
        g["comparisons"] = comparisons.get(name, {})
    est = error_estimates(settings, base, where, axes, comparisons, keys)
    for name, e in est.items():
        settings[name]["error_estimate"] = e
    return {"schema": SCHEMA, "baseline": base, "scores": list(keys), "axes": axes, "settings": settings,
            "criterion": f"within the seed spread: |diff| <= {SIGMA_BAND:g} sigma, sigma = s_seed(baseline) "
                         "sqrt(1/n + 1/n_ref); rel_error: sum over axes of |diff|/|reference| against each "
                         "axis' finest setting",
            "cost": "particle_steps (atoms x steps); ties broken by the mean measured wall_s"}


# --- the decision (wetshear predict --dem-settings) ----------------------------------------------
def _float(x) -> float:
    """A number of a loaded JSON document (None, JSON's NaN, -> NaN)."""
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def validate(doc, where: str = "dem-settings") -> dict:
    """``doc`` checked as a dem_settings.json; UserError naming the file and the field."""
    if not isinstance(doc, dict):
        raise UserError(f"{where}: expected a JSON object")
    if doc.get("schema") != SCHEMA:
        raise UserError(f"{where}: field 'schema' must be {SCHEMA!r}, got {doc.get('schema')!r} "
                        "(write it with `wetshear dem-settings`)")
    settings = doc.get("settings")
    if not isinstance(settings, dict) or not settings:
        raise UserError(f"{where}: field 'settings' missing or empty")
    for name, g in settings.items():
        try:
            float(g["cost"]["particle_steps"]["mean"])
            float(g["cost"]["wall_s"]["mean"])
        except (KeyError, TypeError, ValueError):
            raise UserError(f"{where}: settings.{name}.cost lacks particle_steps.mean or wall_s.mean") from None
    if not any("error_estimate" in g for g in settings.values()):
        raise UserError(f"{where}: no setting has an 'error_estimate' (fewer than two comparable settings?)")
    return doc


def load_file(path) -> dict:
    """The checked dem_settings.json at ``path`` (validate); UserError naming the file when it is
    missing, a directory or not such a document."""
    from workflow.records import read_json

    return validate(read_json(path, "DEM settings; run `wetshear dem-settings RUN ...`"), str(path))


def summary_for_study(path, source: str | None = None) -> dict:
    """What a study.json keeps of the dem_settings.json at ``path`` (load_file; the document less
    its per-run scores), with where it came from (``source``, default the path as given) and its
    SHA-256, so that `wetshear predict RUN --quantity C_liq` can choose a DEM setting."""
    from workflow.atomic import sha256_file

    doc = load_file(path)
    return {"source": str(path) if source is None else source, "sha256": sha256_file(path),
            **{k: v for k, v in doc.items() if k != "runs"}}


def choose(doc: dict, tolerance: float, quantity: str = "C_liq") -> dict:
    """The cheapest setting whose estimated relative difference from the finest settings in
    ``quantity`` is <= tolerance.  Returns {"setting", "cost_particle_steps", "wall_s", "error",
    "noise", "resolved", "quantity", "tolerance", "reason", "rejected"}; "setting" None when none
    qualifies.  "resolved" is False when the seed noise of the chosen estimate exceeds the
    tolerance (the difference cannot be told from seed noise at that level); a rejected setting
    has "resolved" True when on one axis alone its difference exceeds the tolerance by more than
    that axis' noise, else False (more seeds could still make it acceptable)."""
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise UserError(f"--tolerance must be a finite number >= 0, got {tolerance!r}")
    known = doc.get("scores", [])
    if quantity not in known:
        raise UserError(f"--quantity {quantity!r}: not a score of the DEM settings (scores: {', '.join(known)})")
    ok, rejected = [], []
    for name, g in doc["settings"].items():
        cost, wall = float(g["cost"]["particle_steps"]["mean"]), float(g["cost"]["wall_s"]["mean"])
        e = (g.get("error_estimate") or {}).get(quantity)
        if e is None:
            rejected.append({"setting": name, "cost_particle_steps": cost, "why": f"not comparable ({g.get('axis')})"})
            continue
        err, noise = _float(e.get("rel_error")), _float(e.get("rel_noise"))
        if not math.isfinite(err) or err > tolerance:
            # a rejection is resolved when one axis alone exceeds the tolerance by more than its noise
            resolved = any(_float(a.get("rel")) - _float(a.get("noise")) > tolerance
                           for a in (e.get("axes") or {}).values())
            rejected.append({"setting": name, "cost_particle_steps": cost, "error": err, "noise": noise,
                             "resolved": resolved,
                             "why": f"error {err:.3g} > {tolerance:g}" + ("" if resolved else
                                    f", but within its seed noise {noise:.3g}: not resolved")})
        else:
            ok.append((cost, wall, err, noise, name))
    ok.sort()
    out = {"quantity": quantity, "tolerance": tolerance, "rejected": rejected, "baseline": doc.get("baseline")}
    if not ok:
        out.update(setting=None, cost_particle_steps=None, wall_s=None, error=None, noise=None, resolved=None,
                   reason=f"no DEM setting has an estimated {quantity} difference <= {tolerance:g} from the finest")
        return out
    cost, wall, err, noise, name = ok[0]
    resolved = bool(noise <= tolerance)         # False too when the noise is unknown (NaN: one seed)
    cheaper = [r for r in rejected if r["cost_particle_steps"] < cost]
    out.update(setting=name, cost_particle_steps=cost, wall_s=wall, error=err, noise=noise, resolved=resolved,
               reason=f"{name} is the cheapest DEM setting ({cost:.3g} particle-steps, {wall:.3g} s measured) with "
                      f"an estimated {quantity} difference {err:.3g} <= {tolerance:g} from the finest settings"
                      + ("" if resolved else
                         "; but the seed noise of that estimate is unknown (fewer than 2 seeds of the baseline)"
                         if not math.isfinite(noise) else
                         f"; but the seed noise of that estimate ({noise:.3g}) exceeds the tolerance: more seeds "
                         "are needed to resolve it")
                      + (("; cheaper settings miss it: " + ", ".join(f"{r['setting']} ({r['why']})" for r in cheaper))
                         if cheaper else "; no cheaper setting was measured"))
    return out
