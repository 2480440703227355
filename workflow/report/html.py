"""The report page index.html: self-contained (figures embedded as base64 PNGs, styles inline,
no scripts), so it renders offline."""
from __future__ import annotations

import base64
import html
import math
from pathlib import Path


def _img(path: Path, alt: str) -> str:
    b64 = base64.b64encode(path.read_bytes()).decode()
    return (f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{b64}" style="max-width:100%">'
            f'<figcaption>{html.escape(alt)} (<a href="{path.name}">{path.name}</a>)</figcaption></figure>')


def _table(rows, header) -> str:
    def cell(v):
        if isinstance(v, float):
            return f"{v:.4g}" if math.isfinite(v) else "n/a"
        return html.escape("n/a" if v is None else str(v))
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{body}</table>"


def _g(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def summary_html(m, study) -> str:
    """One paragraph: the calibrated C_liq, the DEM-continuum agreement, the cheapest tiers."""
    xe = [v for v in m["x_c_rel_error"].values() if v is not None]
    pe = [v for v in m["profile_l2_error"].values() if v is not None]
    parts = [f"Calibrated C_liq* = {m['C_liq']:.4g} +- {m['C_liq_err']:.2g}."]
    if xe:
        parts.append(f"The calibrated full model follows the DEM peak x_c(t) within {100 * max(xe):.1f} % "
                     f"(worst height) and its last-time profiles within {max(pe):.3g} Q0 (RMS).")
    if study is not None:
        from workflow.analysis.predict import predict
        seen = set()
        for tol in (0.05, 0.01):
            d = predict(study, tol, "x_c", "reference")
            if d["tier"] and d["tier"] not in seen:
                seen.add(d["tier"])
                parts.append(f"Cheapest tier within {100 * tol:g} % of the finest continuum model in x_c: "
                             f"{d['tier']} ({d['wall_s']:.2g} s).")
    return "<p><b>Summary.</b> " + html.escape(" ".join(parts)) + "</p>"


def render_html(run: Path, m: dict, cal: dict, study: dict | None, variants: dict | None, figs,
                sections=()) -> str:
    """The self-contained page: metrics ``m`` (build_metrics), calibration.json ``cal``, the study
    and variants (or None), ``figs`` = [(png path, caption), ...] embedded as base64 and further
    ``sections`` (HTML strings, e.g. report/paper_section.py) before the figures."""
    esc = html.escape
    fitp = m["fit"]
    parts = [f"<h1>wetshear validation report: {esc(run.name)}</h1>",
             "<p>DEM (LIGGGHTS + liquid-migration contact model) against the continuum model "
             "dQ/dt = C_liq lap(gdot Q) (MODEL.md 3.1). Non-dimensional units (lengths / d_p, time x gdot_c^s). "
             "Wall times measured on this (shared, 2-core) machine.</p>",
             summary_html(m, study),
             "<h2>Fitted parameters</h2>",
             _table([["C_liq* (calibrated)", m["C_liq"], m["C_liq_err"]],
                     ["C_liq / m^2", m["C_liq_m2"], m["C_liq_err_m2"]],
                     ["W_top", fitp["W_top"], fitp.get("W_top_err")], ["H (2.1)", fitp["H"], fitp.get("H_err")],
                     ["alpha", fitp["alpha"], fitp.get("alpha_err")], ["Q0", m["Q0"], None], ["V*", m["V"], None]],
                    ["parameter", "value", "uncertainty"]),
             f"<p>Shear-rate profile used by the continuum model: {esc(str(fitp['profile_used']))} "
             f"((2.1) fit: {esc(fitp['band_fit_note'])}).</p>"
             f"<p>Calibration: {esc(cal['objective'])}; {cal['fit']['n_snapshots']} snapshots, "
             f"{cal['fit']['n_points']} points, rms residual {cal['fit']['rms_residual']:.3g} Q0; uncertainty = "
             f"max(Jacobian {cal['C_liq_err_jacobian']:.3g}, bootstrap {cal['C_liq_err_bootstrap']:.3g}).</p>",
             "<h2>DEM vs continuum errors</h2>",
             _table([[k, m["x_c_rel_error"][k], m["phi_rel_error"][k], m["profile_l2_error"][k]]
                     for k in m["x_c_rel_error"]], ["height", "x_c rel. error", "phi rel. error",
                                                      "profile RMS / Q0 (last t)"]),
             f"<p>Peak locus x_c(z) mean relative error: {_g(m['peak_locus_rel_error'])}; whole-field RMS / Q0 "
             f"at the last time: {_g(m['field_l2_error'])}. DEM liquid drift (relative): {_g(m['liquid_drift'])}; "
             f"continuum mass drift: {_g(m['continuum_mass_drift'])}.</p>",
             "<h2>Stage wall times</h2>",
             _table([[k, v] for k, v in m["stage_wall_s"].items()], ["stage", "wall s"])]
    if m.get("stage_wall_unreadable"):
        parts.append("<p>Unreadable timing files (left out of the table): "
                     + "; ".join(esc(f"{u['path']}: {u['reason']}") for u in m["stage_wall_unreadable"])
                     + ".</p>")
    if study is not None:
        parts += ["<h2>Speed-accuracy study</h2>",
                  f"<p>Reference: {esc(study['reference'])}. Errors are the maximum over the heights "
                  f"{', '.join(f'{h:.2f}' for h in study['heights'])}. {esc(study['dem_sizes_note'])}.</p>",
                  _table([[t["tier"], t["wall_s"], t["error_ref"]["x_c"], t["error_ref"]["phi"],
                           t["error_ref"]["profile"], t["error_dem"]["x_c"], t["error_dem"]["phi"],
                           t["error_dem"]["profile"]] for t in study["tiers"]],
                         ["tier", "wall s", "x_c/ref", "phi/ref", "profile/ref", "x_c/DEM", "phi/DEM",
                          "profile/DEM"])]
        if study.get("skipped"):
            parts.append("<p>Skipped: " + "; ".join(esc(f"{s['tier']}: {s['reason']}") for s in study["skipped"])
                         + "</p>")
    if variants is not None:
        parts += ["<h2>Beyond the paper</h2>", f"<p>{esc(variants.get('note', ''))}</p>",
                  _table([[n, v["field_l2_error"], v.get("x_c_rel_error_max"), v["wall_s"], v.get("C_liq"),
                           v.get("extra")] for n, v in variants["variants"].items()],
                         ["variant", "RMS/Q0 all t", "max x_c rel. error", "wall s", "C_liq*", "parameter"])]
    if m.get("peclet"):
        parts.append("<p>Local Peclet number at the simplified model's x_c (last time): "
                     + "; ".join(f"{k}: x_c={v['x_c']:.3g}, Pe={v['Pe']:.3g}" for k, v in m["peclet"].items())
                     + " (MODEL.md 2: the paper quotes 0.5, 1, 1.3 at x_c = 4.5, 6, 8 for W = 3; the formula "
                     "gives 1.13, 1.28, 1.23).</p>")
    parts += list(sections)
    parts.append("<h2>Figures</h2>")
    parts += [_img(p, alt) for p, alt in figs]
    parts.append("<h2>Scales</h2>" + _table([[k, v] for k, v in m["scales"].items()], ["scale", "value"]))
    parts.append('<p>Numbers: <a href="metrics.json">metrics.json</a> (keys: docs/workflow.md).</p>')
    style = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}"
             "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;"
             "font-size:90%}figure{margin:1em 0}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>wetshear report {esc(run.name)}</title>"
            f"<style>{style}</style></head><body>" + "\n".join(parts) + "</body></html>\n")
