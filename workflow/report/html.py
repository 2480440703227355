# SPDX-License-Identifier: GPL-2.0-or-later
"""The report page index.html: self-contained (figures embedded as base64 PNGs, styles inline,
no scripts), so it renders offline, and written like a paper's results page.

It opens with a lead paragraph saying what the run shows (report/lead.py), then the tables, the
sections of the other report modules and the figures, each with a caption saying what to look
for.  Every number goes through report/numbers.py (three significant digits and its unit); every
table names its units in the header (or in a unit column).  It cites the project's own docs as
text (e.g. "docs/model.md §2"); it links only to files in its own folder.
"""
from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from workflow.report.numbers import num, numbers_in, pct

DP = "d<sub>p</sub>"
Q0 = "Q<sub>0</sub>"
STYLE = ("body{font-family:Georgia,'DejaVu Serif',serif;max-width:1000px;margin:auto;padding:1em 1.5em;"
         "line-height:1.45;color:#222}h1{font-size:1.7em;margin-bottom:.2em}h2{font-size:1.25em;"
         "margin-top:1.6em;border-bottom:1px solid #ddd}p.sub{color:#555;margin-top:0}"
         "p.lead{font-size:1.08em;background:#f6f6f2;padding:.7em 1em;border-left:4px solid #8a8}"
         "table{border-collapse:collapse;margin:.6em 0;font-family:sans-serif;font-size:88%}"
         "td,th{border:1px solid #bbb;padding:2px 8px}th{background:#eee}td.n{text-align:right;white-space:nowrap}"
         "figure{margin:1.2em 0}figcaption{font-size:92%;color:#333}figcaption b{color:#000}"
         "img{max-width:100%}")


_MODEL = re.compile(r"\bMODEL\.md (\d+)(?![.\d])")


def local(text: str, run: Path) -> str:
    """``text`` with the run folder's absolute path shortened to its name (no machine paths) and
    the design notes' section citations that older records hold (pattern _MODEL; the notes are
    not part of the project) cited as "docs/model.md, section N", which restates them with the
    same numbering."""
    run = Path(run)
    for p in {str(run.resolve()), str(run)}:
        if p not in (".", "/"):
            text = text.replace(p + "/", run.name + "/").replace(p, run.name)
    return _MODEL.sub(r"docs/model.md, section \1", text)


def figure(path: Path, title: str, look: str = "") -> str:
    """A figure embedded as base64, its title in bold and what to look for after it."""
    b64 = base64.b64encode(Path(path).read_bytes()).decode()
    cap = f"<b>{html.escape(title)}.</b> {html.escape(look)}" if look else f"<b>{html.escape(title)}.</b>"
    return (f'<figure><img alt="{html.escape(title)}" src="data:image/png;base64,{b64}">'
            f'<figcaption>{cap} (<a href="{Path(path).name}">{Path(path).name}</a>)</figcaption></figure>')


_NUMERIC = re.compile(r"^(?:[−\d]|n/a$)")


def table(rows, header) -> str:
    """``header``: HTML column titles with their units; cells: HTML strings (formatted numbers are
    right-aligned)."""
    h = "".join(f"<th>{c}</th>" for c in header)
    body = "".join("<tr>" + "".join(f'<td class="n">{c}</td>' if i and _NUMERIC.match(c) else f"<td>{c}</td>"
                                    for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{body}</table>"


def per(v) -> str:
    """A fraction in per cent, for a column whose header says (%)."""
    return pct(v, unit="")


def _height(key: str, m: dict) -> str:
    """'z=2.62' -> '2.62' (the comparison heights, d_p)."""
    return numbers_in(key.removeprefix("z="))


def parameters_html(m: dict, cal: dict) -> str:
    f = m["fit"]
    rows = [["C<sub>liq</sub>* (calibrated; C<sub>liq</sub> / d<sub>p</sub>²)", num(m["C_liq"]), num(m["C_liq_err"]), "–"],
            ["C<sub>liq</sub>", num(m["C_liq_m2"]), num(m["C_liq_err_m2"]), "m²"],
            ["W<sub>top</sub> (eq. 2.1)", num(f["W_top"]), num(f.get("W_top_err")), DP],
            ["H (eq. 2.1)", num(f["H"]), num(f.get("H_err")), DP],
            ["α (eq. 2.1)", num(f["alpha"]), num(f.get("alpha_err")), "–"],
            [f"{Q0}, mean liquid content", num(m["Q0"]), "", "m³ liquid / m³ bed"],
            ["V* (wall speed, V / (d<sub>p</sub> γ̇<sub>c</sub><sup>s</sup>))", num(m["V"]), "", "–"]]
    c = cal["fit"]
    return ("<h2>Fitted parameters</h2>"
            + table(rows, ["quantity", "value", "uncertainty", "unit"])
            + f"<p>Shear-rate profile of the continuum model: {html.escape(str(f['profile_used']))} "
              f"(eq. 2.1 fit: {numbers_in(str(f['band_fit_note']))}). Calibration: "
              f"{numbers_in(str(cal['objective']))}; {num(c['n_snapshots'])} snapshots, {num(c['n_points'])} "
              f"points, RMS residual {pct(c['rms_residual'])} of {Q0}. The uncertainty is the larger of the "
              f"Jacobian estimate ({num(cal['C_liq_err_jacobian'])}) and the bootstrap "
              f"({num(cal['C_liq_err_bootstrap'])}).</p>")


def errors_html(m: dict) -> str:
    rows = [[_height(k, m), per(m["x_c_rel_error"][k]), per(m["phi_rel_error"][k]), per(m["profile_l2_error"][k])]
            for k in m["x_c_rel_error"]]
    return ("<h2>DEM against the calibrated continuum model</h2>"
            "<p>At each comparison height: the mean relative difference over the windows of the peak "
            "position x<sub>c</sub> (docs/model.md §2, eq. (4.1)) and of the accumulated liquid φ "
            "(eq. 4.2), and the RMS difference of the profile Q(x) at the last window.</p>"
            + table(rows, [f"height z ({DP})", "x<sub>c</sub> difference (%)", "φ difference (%)",
                           f"profile RMS, last window (% of {Q0})"])
            + f"<p>Peak locus x<sub>c</sub>(z) at the last window: mean relative difference "
              f"{pct(m.get('peak_locus_rel_error'))}; whole field at the last window: RMS {pct(m.get('field_l2_error'))} "
              f"of {Q0}. Conservation: the DEM's total liquid drifted by at most {num(m.get('liquid_drift'))} "
              f"(relative), the continuum's by {num(m.get('continuum_mass_drift'))}.</p>")


def walls_html(m: dict, run: Path) -> str:
    out = ["<h2>Stage wall times</h2>",
           table([[html.escape(k), num(v)] for k, v in m["stage_wall_s"].items()], ["stage", "wall time (s)"])]
    if m.get("stage_wall_unreadable"):
        out.append("<p>Unreadable timing files (left out of the table): "
                   + "; ".join(html.escape(local(f"{u['path']}: {u['reason']}", run)) for u in m["stage_wall_unreadable"])
                   + ".</p>")
    return "".join(out)


def study_html(study: dict, run: Path) -> str:
    hs = ", ".join(num(h) for h in study["heights"])
    rows = [[numbers_in(t["tier"]), num(t["wall_s"]), per(t["error_ref"]["x_c"]), per(t["error_ref"]["phi"]),
             per(t["error_ref"]["profile"]), per(t["error_dem"]["x_c"]), per(t["error_dem"]["phi"]),
             per(t["error_dem"]["profile"])] for t in study["tiers"]]
    out = ["<h2>Speed against accuracy</h2>",
           f"<p>Every model tier against the finest continuum model ({numbers_in(study['reference'])}) and "
           f"against this run's DEM: the largest difference over the heights {hs} {DP}. "
           f"{numbers_in(local(study['dem_sizes_note'], run))}.</p>",
           table(rows, ["tier", "wall time (s)", "x<sub>c</sub> vs finest (%)", "φ vs finest (%)",
                        f"profile vs finest (% of {Q0})", "x<sub>c</sub> vs DEM (%)", "φ vs DEM (%)",
                        f"profile vs DEM (% of {Q0})"])]
    if study.get("skipped"):
        out.append("<p>Skipped: " + "; ".join(numbers_in(local(f"{s['tier']}: {s['reason']}", run))
                                              for s in study["skipped"]) + ".</p>")
    if study.get("dem_settings"):
        out.append(dem_settings_html(study["dem_settings"], run))
    return "".join(out)


def dem_settings_html(ds: dict, run: Path) -> str:
    """The DEM's own speed-accuracy trade (the study's --dem-settings, workflow.analysis.dem_settings):
    per setting its axis, seeds, work and estimated C_liq difference from the finest settings, and
    the cheapest setting within 10 %."""
    from workflow.analysis.dem_settings import choose

    q = "C_liq" if "C_liq" in ds.get("scores", []) else None
    rows = []
    for name, g in sorted(ds["settings"].items(), key=lambda kv: kv[1]["cost"]["particle_steps"]["mean"]):
        e = (g.get("error_estimate") or {}).get(q) if q else None
        rows.append([html.escape(name), html.escape(str(g.get("axis"))), html.escape(",".join(map(str, g.get("seeds", [])))),
                     num(g["cost"]["particle_steps"]["mean"]), num(g["cost"]["wall_s"]["mean"]),
                     per(e.get("rel_error")) if e else "-", per(e.get("rel_noise")) if e else "-"])
    out = ["<h3>The DEM's own settings</h3>",
           f"<p>Time step, periodic length and rank count of the DEM, measured on "
           f"{html.escape(local(str(ds['source']), run))} (baseline {html.escape(str(ds['baseline']))}; "
           "docs/scenes.md, \"The DEM's speed-accuracy trade\"): the estimated relative difference of "
           "C<sub>liq</sub>* from the finest settings, and its seed noise.</p>",
           table(rows, ["setting", "axis", "seeds", "work (particle-steps)", "wall time (s)",
                        "C<sub>liq</sub>* difference (%)", "seed noise (%)"])]
    if q:
        c = choose(ds, 0.1, q)
        out.append(f"<p>Cheapest within 10 % in C<sub>liq</sub>*: {html.escape(c['setting'] or 'none')}. "
                   f"{numbers_in(c['reason'])}.</p>")
    return "".join(out)


def variants_html(variants: dict, run: Path) -> str:
    rows = [[html.escape(n), per(v["field_l2_error"]), per(v.get("x_c_rel_error_max")), num(v["wall_s"]),
             num(v.get("C_liq")), numbers_in(str(v.get("extra") or ""))] for n, v in variants["variants"].items()]
    return ("<h2>Beyond the paper</h2>"
            f"<p>{numbers_in(local(str(variants.get('note', '')), run))}</p>"
            + table(rows, ["variant", f"field RMS, all windows (% of {Q0})", "largest x<sub>c</sub> difference (%)",
                           "wall time (s)", "C<sub>liq</sub>* (–)", "parameter"]))


def peclet_html(m: dict) -> str:
    if not m.get("peclet"):
        return ""
    items = "; ".join(f"z = {_height(k, m)} {DP}: x<sub>c</sub> = {num(v['x_c'], DP)}, Pe = {num(v['Pe'])}"
                      for k, v in m["peclet"].items())
    return (f"<p>Local Péclet number at the simplified model's peak at the last window: {items} "
            "(docs/model.md §2, \"Drift + diffusion split\": the paper quotes 0.5, 1 and 1.3 at "
            "x<sub>c</sub> = 4.5, 6 and 8 for W = 3; the formula gives 1.13, 1.28 and 1.23).</p>")


SCALES = {"length_scale_m": ("length, d<sub>p</sub>", "m"), "time_scale_s": ("time, 1/γ̇<sub>c</sub><sup>s</sup>", "s"),
          "shear_rate_scale_1_s": ("shear rate, γ̇<sub>c</sub><sup>s</sup>", "1/s"),
          "velocity_scale_m_s": ("velocity, d<sub>p</sub> γ̇<sub>c</sub><sup>s</sup>", "m/s"),
          "c_liq_scale_m2": ("C<sub>liq</sub>, d<sub>p</sub>²", "m²"), "input_V": ("wall speed V", "m/s"),
          "input_W_top": ("band width at the surface W<sub>top</sub>", "m"), "V_nd": ("V* = V / (d<sub>p</sub> γ̇<sub>c</sub><sup>s</sup>)", "–")}


def scales_html(m: dict) -> str:
    sc = m.get("scales") or {}
    rows = [[label, num(sc[k]), unit] for k, (label, unit) in SCALES.items() if k in sc]
    return ("<h2>Scales</h2><p>The continuum model is non-dimensional (docs/model.md §2): lengths in "
            f"{DP}, times t* = t γ̇<sub>c</sub><sup>s</sup> with γ̇<sub>c</sub><sup>s</sup> = √(2/π) (V/W<sub>top</sub>) "
            "e<sup>−3/2</sup>, C<sub>liq</sub>* = C<sub>liq</sub> / d<sub>p</sub>².</p>"
            + table(rows, ["scale", "value", "unit"]))


def render_html(run: Path, m: dict, cal: dict, study: dict | None, variants: dict | None, figs,
                sections=(), lead: str = "") -> str:
    """The self-contained page: metrics ``m`` (build_metrics), calibration.json ``cal``, the study
    and variants (or None), ``figs`` = [(png path, title[, what to look for]), ...] embedded as
    base64, the ``lead`` paragraph (report/lead.py) and further ``sections`` (HTML strings, e.g.
    report/paper_section.py) before the figures."""
    run = Path(run)
    esc = html.escape
    parts = [f"<h1>Liquid migration in a sheared wet granular bed: {esc(run.name)}</h1>",
             "<p class='sub'>wetshear validation report: the DEM (LIGGGHTS with the liquid-migration contact "
             "model, docs/model.md §3) against the continuum drift-diffusion model (section 2), "
             "coarse-grained as in section 4. Wall times measured on this machine.</p>",
             lead,
             parameters_html(m, cal), errors_html(m), peclet_html(m), walls_html(m, run)]
    if study is not None:
        parts.append(study_html(study, run))
    if variants is not None:
        parts.append(variants_html(variants, run))
    parts += [local(s, run) for s in sections]
    parts.append("<h2>Figures</h2>")
    parts += [figure(f[0], f[1], f[2] if len(f) > 2 else "") for f in figs]
    parts.append(scales_html(m))
    parts.append('<p>Every number of this page, unrounded: <a href="metrics.json">metrics.json</a> (its keys: '
                 'docs/workflow.md, "metrics.json"). Documents cited: docs/model.md, docs/workflow.md of the '
                 "wetshear source.</p>")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>wetshear report {esc(run.name)}</title>"
            f"<style>{STYLE}</style></head><body>" + "\n".join(parts) + "</body></html>\n")
