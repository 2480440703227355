# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's "How much DEM is enough" section, from the run's forecast trade
(forecast/forecast.json, workflow.analysis.forecast_trade; docs/workflow.md, same heading).

Every number of the paragraph and the table is read from forecast.json: the worst x_c error of
the forecasts calibrated on the first T s (own seeds, cross-seed, against the seed mean) per
estimator, the DEM each needs, the seed spread, the cheapest route within the tolerance, the
whole-run fit beside it, and what the band centre does (drain, late re-wetting) that a constant
C_liq cannot follow.  ``recommendation`` gives the C_liq a user should take for prediction
(metrics.json ``headline.C_liq_forecast``).
"""
from __future__ import annotations

import html
import math
import re
from pathlib import Path

from workflow.report.numbers import num, pct
from workflow.report.paper_section import Section


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _mean(vals):
    vals = [v for v in vals if _finite(v)]
    return sum(vals) / len(vals) if vals else None


def recommendation(doc: dict, run_name: str | None = None) -> dict | None:
    """The C_liq to take for prediction: the calibration route on the scene's own seeds (first T s)
    that forecasts best (least worst x_c error over heights and seeds, cross-seed included), its C_liq* (of
    ``run_name``'s own calibration when it is one of the seeds, else the mean over the seeds), its
    measured error, the cheapest route within the trade's tolerance, the whole-run fit beside
    them, and why the two differ (``why``: plain text of why_text)."""
    ch = doc.get("choice") or {}
    # routes on the scene's own seeds (one C per seed, each measured); a cheap cell's seeds give
    # several Cs of which none is the scene's own (the section reports them beside)
    own_routes = [c for c in ch.get("candidates") or [] if c.get("T_s") is not None]
    route = min(own_routes or [{}], key=lambda c: c.get("error", math.inf))
    if not route.get("route"):
        return None
    T, est = route.get("T_s"), route.get("estimator")
    rows = [r for r in doc.get("forecasts", []) if r["estimator"] == est and r["band"] == "window"
            and (r["kind"] == "own" if T is not None else r["kind"] == "cheap_cell")
            and (T is None or math.isclose(r["T_s"], T)) and not r.get("whole_run")]
    own = [r for r in rows if r["calibrated_on"] == run_name]
    C = own[0]["C_liq"] if own else _mean(r["C_liq"] for r in rows)
    D_route = own[0]["D_forecast_last"] if own else _mean(r["D_forecast_last"] for r in rows)
    own_whole = [r for r in doc.get("whole_run", []) if r.get("kind", "own") == "own"]
    whole = [r for r in own_whole if r["calibrated_on"] == run_name] or own_whole
    w = whole[0] if whole else {}
    # the whole-run fits' worst error, over the seeds and cross-seed like the routes'
    w_err = max((v for r in doc.get("whole_run", []) for v in (r.get("x_c_error") or {}).values() if _finite(v)),
                default=None)
    rec = {"C_liq": C, "route": route["route"], "T_s": T, "estimator": est, "x_c_error_worst": route.get("error"),
           "within_tolerance": route.get("error", math.inf) <= (ch.get("tolerance") or 0), "tolerance": ch.get("tolerance"),
           "cheapest_within_tolerance": ch.get("route"), "whole_run_C_liq": w.get("C_liq"),
           "whole_run_x_c_error_worst": w_err, "D_dem_last": w.get("D_dem_last"),
           "D_forecast_last_whole_run": w.get("D_forecast_last"), "D_forecast_last": D_route, "convention": "paper"}
    rec["why"] = html.unescape(re.sub("<[^>]+>", "", why_text(doc, rec)))
    return rec


def why_text(doc: dict, rec: dict) -> str:
    """Why the early and the whole-run C differ, from the band centre's measured D(t)."""
    fig = doc.get("figure") or {}
    D = fig.get("D_dem") or []
    t = fig.get("t_star") or []
    if len(D) < 3:
        return ""
    k = min(range(len(D)), key=lambda i: D[i])
    return (f"Why the two differ: the band centre (|x| &lt; W/√2) of the DEM drains to {num(D[k])} Q<sub>0</sub> "
            f"by t* = {num(t[k])} and then stays or re-wets (it ends at {num(D[-1])} Q<sub>0</sub>), while a "
            "constant-C model keeps draining it towards its steady level; the whole-run fit lowers C to "
            f"match that late band centre (its forecast ends there at {num(rec.get('D_forecast_last_whole_run'))} "
            "Q<sub>0</sub>) and so moves the peak too slowly. The early windows see the drain that moves the "
            f"peak, and their C drains the band centre far below the DEM's (to {num(rec.get('D_forecast_last'))} "
            "Q<sub>0</sub> at the end): neither C follows the band centre's late stall, and only the early one "
            "follows the peak.")


def section_html(doc: dict, rec: dict | None) -> str:
    ests = doc["estimators"]
    spread = doc.get("seed_spread") or {}
    whole = {r["calibrated_on"]: r["dem_cost"]["particle_steps"] for r in doc.get("whole_run", [])}
    full = max(whole.values()) if whole else None
    head = ["T (s of shear)", "DEM (% of the run's particle-steps)", "wall (s, prorated)"]
    for e in ests:
        head += [f"{e}: own (%)", f"{e}: cross-seed (%)", f"{e}: vs seed mean (%)"]
    rows = []
    for T in doc["x_c_error"][ests[0]]:
        if all(doc["x_c_error"][e].get(T) is None for e in ests):     # too short for a calibration
            continue
        costs = doc["cost"].get(T) or {}
        c = max(costs.values(), key=lambda c: c["particle_steps"]) if costs else None
        r = [T, pct(c["particle_steps"] / full) if c and full else "–", num(c["wall_s"]) if c else "–"]
        for e in ests:
            r += [pct(doc["x_c_error"][e].get(T)) if doc["x_c_error"][e].get(T) is not None else "–",
                  pct(doc["cross_seed"][e].get(T)) if doc["cross_seed"][e].get(T) is not None else "–",
                  pct(doc["vs_mean"][e].get(T)) if doc["vs_mean"][e].get(T) is not None else "–"]
        rows.append(r)
    table = ("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"
             + "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows) + "</table>")
    words = [f"Calibrated on the first T s of shear of one seed (W(z) and C<sub>liq</sub> from those CG windows "
             f"alone) and run from a seed's initial state, the full model forecasts the peak trajectory "
             f"x<sub>c</sub>(t) of seeds {', '.join(str(s) for s in doc['seeds'])} "
             f"({', '.join(html.escape(r) for r in doc['runs'])}). The table gives the worst mean relative "
             "x<sub>c</sub> error over the comparison heights and seeds, over t* from 10 to the run's end."]
    sp = [v for v in spread.values() if _finite(v)]
    if sp:
        words.append(f"The seeds themselves differ by up to {pct(max(sp))} in x<sub>c</sub>(t) ("
                     + ", ".join(f"{html.escape(k)}: {pct(v)}" for k, v in spread.items() if _finite(v))
                     + "): no forecast of one seed can be judged below that.")
    if rec:
        words.append(f"<b>For prediction take C<sub>liq</sub>* = {num(rec['C_liq'])}</b> ({html.escape(rec['route'])}, "
                     f"the route that forecasts best: worst x<sub>c</sub> error {pct(rec['x_c_error_worst'])}, own seeds "
                     "and cross-seed"
                     + ("" if rec["within_tolerance"] else f", more than the tolerance {pct(rec['tolerance'])}")
                     + f"), not the whole-run fit C<sub>liq</sub>* = {num(rec['whole_run_C_liq'])} (worst error "
                     f"{pct(rec['whole_run_x_c_error_worst'])}).")
        cheap = rec.get("cheapest_within_tolerance")
        words.append(f"The cheapest route within {pct(rec['tolerance'])}: {html.escape(cheap)}." if cheap else
                     f"No route is within {pct(rec['tolerance'])}.")
        words.append(why_text(doc, rec))
    g = doc.get("goal") or {}
    if g:
        met = [r for r in g.get("routes", []) if r.get("met")]
        words.append(f"Goal (at most {pct(g['dem_fraction_max'])} of the run's shear time, within {pct(g['tolerance_used'])}"
                     " in x<sub>c</sub>, both seeds and cross-seed): "
                     + ("<b>met</b> by " + ", ".join(html.escape(r["route"]) + f" ({pct(r['error'])})" for r in met)
                        if met else "<b>not met</b>"
                        + (": " + ", ".join(html.escape(r["route"]) + f" {pct(r['error'])}" for r in g.get("routes", []))
                           if g.get("routes") else " (no route of that length was measured)")) + ".")
    cheap = doc.get("cheap_cell") or []
    if cheap:
        by = {}
        for r in cheap:
            by.setdefault(r["estimator"], []).append(r)
        words.append("Calibrated on whole runs of a cheaper cell (" + ", ".join(sorted({html.escape(r['calibrated_on'])
                                                                                     for r in cheap})) + "): "
                     + "; ".join(f"{e}: C* {num(_mean(r['C_liq'] for r in rs))}, worst error "
                                 f"{pct(max(r['x_c_error_worst'] for r in rs))}" for e, rs in by.items()) + ".")
    return ("<h2>How much DEM is enough</h2>" + "<p>" + " ".join(w for w in words if w) + "</p>" + table
            + "<p>Costs: the DEM each calibration needs (fill, settle and shear to T), wall time prorated from the "
            "run's complete.json. The band W(z) from the calibration windows alone; with the whole run's W(z) "
            "the field forecasts' worst errors are "
            + ", ".join(f"{T} s: {pct(v)}" for T, v in (doc.get("band_from_whole_run") or {}).items() if v is not None)
            + ".</p>")


def forecast_section(doc: dict | None, rdir: Path, run_name: str | None = None) -> Section | None:
    """The section (figure, HTML, metrics) of a forecast.json document, or None without one."""
    if not doc:
        return None
    from workflow.analysis.predict import check_trade
    from workflow.report.forecast_figure import fig_forecast

    check_trade(doc, f"forecast.json of {run_name or 'the run'} (forecast trade)", report=True)   # not a KeyError

    rec = recommendation(doc, run_name)
    fig = fig_forecast(doc, Path(rdir) / "forecast.png")
    m = {k: doc.get(k) for k in ("seeds", "runs", "T_s", "estimators", "x_c_error", "cross_seed", "vs_mean",
                                 "seed_spread", "band_from_whole_run", "goal")}
    m["choice"] = {k: v for k, v in (doc.get("choice") or {}).items() if k != "candidates"}
    m["recommendation"] = rec
    return Section(metrics=m, figs=[(fig, "How much DEM is enough: x_c(t) forecast from the first T s, the band "
                                          "centre, and the forecast error against T",
                                     "The lines from short calibrations should follow the DEM points; the last "
                                     "panel shows how the worst error falls (or not) with the DEM length.")],
                   html=section_html(doc, rec))


def markdown_table(doc: dict) -> str:
    """The trade's table for docs/workflow.md (tests/workflow/test_forecast_docs.py keeps the docs'
    copy equal to the shipped forecast.json): per estimator and T, the worst x_c error of the own
    seeds, cross-seed and against the seed mean, the C_liq* of each seed's calibration, and the
    DEM it needs; the whole-run fits and the cheap cell below."""
    def p(v):
        return "–" if v is None or not _finite(v) else f"{100 * v:.1f} %"

    full = max((r["dem_cost"]["shear_s"] for r in doc.get("whole_run", [])), default=None)
    lines = ["| estimator | T (s of shear) | shear used (% of the run) | C* by seed | own seed | cross-seed | "
             "vs seed mean |", "|---|---|---|---|---|---|---|"]
    for est in doc["estimators"]:
        for T in doc["x_c_error"][est]:
            rows = [r for r in doc["forecasts"] if r["kind"] == "own" and r["estimator"] == est
                    and r["band"] == "window" and f"{r['T_s']:g}" == T and not r.get("whole_run")]
            if not rows:
                continue
            used = max(r["shear_s_used"] for r in rows)
            Cs = " / ".join(f"{r['C_liq']:.3g}" for r in sorted(rows, key=lambda r: str(r["target_seed"])))
            lines.append(f"| {est} | {T} | {100 * used / full:.1f} % | {Cs} | {p(doc['x_c_error'][est][T])} | "
                         f"{p(doc['cross_seed'][est].get(T))} | {p(doc['vs_mean'][est].get(T))} |")
    whole = doc.get("whole_run", [])
    for r in [r for r in whole if r.get("kind", "own") == "own"]:
        cross = [max(v for v in c["x_c_error"].values() if v is not None) for c in whole
                 if c.get("kind") == "cross_seed" and c["calibrated_on"] == r["calibrated_on"]]
        lines.append(f"| field, whole run ({r['calibrated_on']}) | {r['T_s']:.0f} | 100 % | {r['C_liq']:.3g} | "
                     f"{p(max(v for v in r['x_c_error'].values() if v is not None))} | "
                     f"{p(max(cross)) if cross else ''} | |")
    by = {}
    for r in doc.get("cheap_cell", []):
        by.setdefault(r["estimator"], []).append(r)
    for est, rs in by.items():
        names = sorted({r["calibrated_on"] for r in rs})
        Cs = " / ".join(f"{c:.3g}" for c in sorted({r["C_liq"] for r in rs}))
        lines.append(f"| {est}, cheap cell ({', '.join(names)}, whole runs) | | | {Cs} | "
                     f"{p(max(r['x_c_error_worst'] for r in rs))} (all seeds) | | |")
    sp = doc.get("seed_spread") or {}
    lines.append("")
    lines.append("Seed spread of x_c(t): " + ", ".join(f"{k}: {p(v)}" for k, v in sp.items()) + "." if sp else
                 "Seed spread: one seed only.")
    return "\n".join(lines)


if __name__ == "__main__":      # python -m workflow.report.forecast_section FORECAST.json: the docs table
    import json
    import sys

    print(markdown_table(json.loads(Path(sys.argv[1]).read_text())))
