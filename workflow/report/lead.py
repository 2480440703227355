# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's lead paragraph: what the run shows, in words, with its headline numbers.

The headline numbers (also metrics.json's ``headline``): the calibrated C_liq* with its fit
error and, when the scene's seed runs were aggregated (runs/SCENE-ensemble/ensemble.json), the
spread over the seeds; how far the calibrated continuum model's peak x_c(t) is from the DEM's;
and the cost (the DEM's wall time against the calibrated continuum model's, and the cheapest
tier of the speed-accuracy study within 5 % of the finest continuum model).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from workflow.records import CompletionRecord
from workflow.report.numbers import num, numbers_in, pct, pm

TOLERANCE = 0.05        # the study's tier: within 5 % of the finest continuum model in x_c


@dataclass
class Lead:
    html: str
    headline: dict = field(default_factory=dict)


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def peak_motion(cmp: dict) -> dict | None:
    """The DEM's peak at the highest comparison height: z, x_c at its first and last finite window
    (after the baseline) and the times (t*)."""
    ph = cmp.get("per_height") or {}
    if not ph:
        return None
    key = max(ph, key=lambda k: ph[k]["z"])
    h = ph[key]
    pts = [(t, x) for t, x in zip(h["t"][1:], h["x_c_dem"][1:]) if _finite(x)]
    if len(pts) < 2:
        return None
    return {"z": h["z"], "t0": pts[0][0], "x_c0": pts[0][1], "t1": pts[-1][0], "x_c1": pts[-1][1]}


def cheapest_tier(study: dict | None) -> dict | None:
    if study is None:
        return None
    from workflow.analysis.predict import predict
    d = predict(study, TOLERANCE, "x_c", "reference")
    return {"tier": d["tier"], "wall_s": d["wall_s"], "error": d.get("error")} if d.get("tier") else None


def law_table(name: str | None, params: dict, fit: dict, C, C_err) -> str:
    """The transport law's parameter table, derived from its Params declaration (continuum.laws):
    name, unit, valid range, value and (when fitted) error; empty for the paper's law."""
    if not name or name == "paper":
        return ""
    from continuum import laws

    try:
        specs = laws.get(name).specs()
    except laws.LawError:
        return ""
    rows = []
    for s in specs:
        if s.name == "C_liq":
            val, err = C, C_err
        else:
            val, err = params.get(s.name), (fit.get(s.name) or {}).get("err")
        rows.append(f"<tr><td>{s.name}</td><td>{s.unit}</td><td>{num(s.lo)} .. {num(s.hi)}</td>"
                    f"<td>{pm(val, err) if _finite(err) else num(val)}</td><td>{s.doc}</td></tr>")
    return (f"The transport law is <b>{name}</b> ({laws.get(name).section}):</p><table class=\"law\"><tr><th>parameter"
            "</th><th>unit</th><th>range</th><th>value</th><th>meaning</th></tr>" + "".join(rows) + "</table><p class=\"lead\">")


def lead(m: dict, cmp: dict, study: dict | None, ensemble: dict | None, complete: CompletionRecord | None,
         forecast: dict | None = None) -> Lead:
    """The lead paragraph (HTML) and its numbers, from metrics.json ``m``, compare_fields ``cmp``,
    the study, the seed ensemble (or None), dem/complete.json (or None) and the forecast trade's
    recommendation (report/forecast_section.recommendation, or None)."""
    hl: dict = {"C_liq": m.get("C_liq"), "C_liq_err": m.get("C_liq_err"), "C_liq_m2": m.get("C_liq_m2")}
    words = []
    sc = m.get("scales") or {}
    mv = peak_motion(cmp)
    if mv:
        tscale = sc.get("time_scale_s")
        span = (f"t* = {num(mv['t1'])} on this run's time scale, {num(mv['t1'] * tscale, 's')} of shear"
                if _finite(tscale) else f"t* = {num(mv['t1'])}")
        moved = "away from" if mv["x_c1"] > mv["x_c0"] else "towards"
        words.append(f"Over the shear ({span}) the DEM's liquid peak at z = {num(mv['z'], 'd<sub>p</sub>')} moved "
                     f"{moved} the slit, from x<sub>c</sub> = {num(mv['x_c0'], 'd<sub>p</sub>')} in the first "
                     f"window to <b>{num(mv['x_c1'], 'd<sub>p</sub>')}</b> in the last.")
        hl["x_c_dem"] = mv
    spread = ""
    e = ((ensemble or {}).get("estimators") or {}).get("field")
    if e and e.get("n", 0) >= 2:
        spread = (f"; over {e['n']} seeds of the scene it is {pm(e['mean'], e['sem'])} (standard error; "
                  f"run-to-run standard deviation {num(e['std'])})")
        hl["C_liq_seeds"] = {k: e.get(k) for k in ("n", "mean", "sem", "std", "min", "max")}
    until = m.get("C_liq_until_s")
    where = (f"on the coarse-grained field of the first {num(until, 's')} of shear (the calibration that "
             "forecasts this run, section \"How much DEM is enough\")" if _finite(until)
             else "on the whole coarse-grained field")
    words.append(f"Calibrated {where}, the continuum model dQ/dt = C<sub>liq</sub> "
                 "∇²(γ̇Q) (docs/model.md §2, eq. (3.1)) needs "
                 f"<b>C<sub>liq</sub>* = {pm(m.get('C_liq'), m.get('C_liq_err'))}</b> "
                 f"(C<sub>liq</sub> = {num(m.get('C_liq_m2'), 'm²')}; paper convention of eq. 2.2){spread}"
                 + (f"; fitted to the whole run it would be {pm(m.get('C_liq_whole_run'), m.get('C_liq_whole_run_err'))}"
                    if _finite(until) and _finite(m.get("C_liq_whole_run")) else "") + ".")
    if _finite(until):
        hl["C_liq_until_s"], hl["C_liq_whole_run"] = until, m.get("C_liq_whole_run")
    mig = m.get("migration") or {}
    if _finite(mig.get("solid_fraction_change")) and _finite(mig.get("D_first")) and _finite(mig.get("D_last")):
        # compaction or dilation of the band changes Q without liquid moving (docs/model.md §4)
        sign = "+" if mig["saturation_change_rel"] > 0 else ""
        words.append(f"At the band centre the liquid went from {num(mig['D_first'])} to {num(mig['D_last'])} Q<sub>0</sub> "
                     f"(first window to the last quarter) while the solid fraction went from "
                     f"{num(mig['solid_fraction_first'])} to {num(mig['solid_fraction_last'])}: the liquid per solid "
                     f"volume (saturation Q/φ) changed by {sign}{pct(mig['saturation_change_rel'])}.")
        hl["band_solid_fraction_change"] = mig["solid_fraction_change"]
    if m.get("C_liq_resolved") is False:          # migration into the band, or none: a result
        words.append(f"<b>That C<sub>liq</sub> is not resolved</b>: {numbers_in(m.get('C_liq_note') or '')}.")
        hl["C_liq_resolved"], hl["migration"] = False, m.get("migration")
    xe = [v for v in (m.get("x_c_rel_error") or {}).values() if _finite(v)]
    fe = m.get("field_l2_error")
    if xe:
        worst = max(m["x_c_rel_error"], key=lambda k: m["x_c_rel_error"][k] if _finite(m["x_c_rel_error"][k]) else -1)
        hl["x_c_rel_error_max"] = max(xe)
        words.append(f"With it the model's peak x<sub>c</sub>(t) differs from the DEM's by <b>{pct(max(xe))}</b> "
                     f"(mean relative difference over the windows, at the worst height z = "
                     f"{numbers_in(worst.removeprefix('z='))} d<sub>p</sub>)"
                     + (f", and its field at the last window by {pct(fe)} of Q<sub>0</sub> (RMS)"
                        if _finite(fe) else "") + ".")
    bc = m.get("band_centre") or {}
    if _finite(bc.get("mean_abs_error")):
        # the band-centre liquid weighs as much as x_c (docs/workflow.md "Transport laws")
        words.append(f"At the band centre the model's liquid D(t) ends at <b>{num(bc['D_model_last'])} Q<sub>0</sub></b> "
                     f"where the DEM's ends at <b>{num(bc['D_dem_last'])} Q<sub>0</sub></b> (mean absolute difference "
                     f"<b>{num(bc['mean_abs_error'])} Q<sub>0</sub></b> over the windows)"
                     + (f", with the transport law {bc['law']}" if bc.get("law") not in (None, "paper") else "") + ".")
        hl["D_error"], hl["D_dem_last"], hl["D_model_last"] = bc["mean_abs_error"], bc["D_dem_last"], bc["D_model_last"]
    lawm = m.get("law") or {}
    table = law_table(lawm.get("name"), lawm.get("params") or {}, lawm.get("fit") or {}, m.get("C_liq"), m.get("C_liq_err"))
    if table:
        words.append(table)
    sel = (lawm.get("selection") or {})
    if sel.get("reason"):
        words.append(f"Transport law: {numbers_in(sel['reason'])} (<code>wetshear laws</code>).")
        hl["law_selection"] = sel.get("law")
    gr = ((m.get("law") or {}).get("grounds") or {})
    if _finite(gr.get("nu_first")) and _finite(gr.get("nu_last")):
        ks = [k for k in gr.get("k_centre") or [] if _finite(k)]
        phi = gr.get("band_solid_fraction") or {}
        words.append(f"What the laws rest on (<code>wetshear grounds</code>): the bridges' rupture rate per unit strain "
                     f"went from {pm(gr['nu_first'], gr.get('nu_first_err'))} in the first quarter of the shear to "
                     f"{pm(gr['nu_last'], gr.get('nu_last_err'))} in the last (seen at the dump interval)"
                     + (f"; the grains' self-diffusion across the band is k = D<sub>self</sub>/(γ̇ d<sub>p</sub>²) = "
                        f"{num(min(ks))}-{num(max(ks))}" if ks else "")
                     + (f"; the band's solid fraction went from {num(phi['first'])} to {num(phi['last_quarter'])}"
                        if _finite(phi.get("first")) and _finite(phi.get("last_quarter")) else "") + ".")
    if forecast and _finite(forecast.get("C_liq")):
        words.append(f"For prediction{'' if _finite(until) else ', though,'} take "
                     f"<b>C<sub>liq</sub>* = {num(forecast['C_liq'])}</b> "
                     f"({numbers_in(forecast['route'])}, the route that forecasts best): it forecasts x<sub>c</sub>(t) of the seeds within "
                     f"{pct(forecast['x_c_error_worst'])} (worst height and seed, cross-seed included), the whole-run "
                     f"fit within {pct(forecast['whole_run_x_c_error_worst'])}, because the band centre's late stall "
                     "and re-wetting, which a constant C cannot follow, pull the whole-run fit down (section "
                     "\"How much DEM is enough\").")
        hl["C_liq_forecast"] = forecast
    walls = m.get("stage_wall_s") or {}
    dem_s = complete.wall_time_s if complete else walls.get("dem")
    cont_s = walls.get("continuum")
    cost = []
    if _finite(dem_s):
        ranks = complete.ranks if complete else None
        rate = complete.particle_steps_per_s if complete else None
        cost.append(f"the DEM took <b>{num(dem_s, 's')}</b>"
                    + (f" on {num(ranks)} rank{'s' if ranks != 1 else ''}" if _finite(ranks) else "")
                    + (f" ({num(rate)} particle-steps/s)" if _finite(rate) else ""))
        hl["dem_wall_s"] = dem_s
    if _finite(cont_s):
        cost.append(f"the calibrated continuum runs took {num(cont_s, 's')}")
        hl["continuum_wall_s"] = cont_s
    cheap = cheapest_tier(study)
    if cheap:
        cost.append(f"the cheapest model within {100 * TOLERANCE:g} % of the finest continuum model in x<sub>c</sub> "
                    f"is {numbers_in(cheap['tier'])} ({num(cheap['wall_s'], 's')})")
        hl["cheapest_tier"] = cheap
    if cost:
        words.append("Cost on this machine: " + "; ".join(cost) + ".")
    return Lead(html='<p class="lead"><b>What this run shows.</b> ' + " ".join(words) + "</p>", headline=hl)
