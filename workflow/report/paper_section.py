# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's "against the paper" section (workflow.analysis.paper_comparison; docs/model.md §5).

Shown for paper-width runs (L = 60 d_p) or when asked (``wetshear report RUN --paper``): three
figures (W(z) and the peak locus; x_c(t) at z = 3.6 and 5.4; Q(x) at the last time), the tables
of the fit, C*, x_c(72), the criteria and the cost, and metrics.json's ``paper_comparison``.
"""
from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workflow.analysis import paper_comparison as pc
from workflow.records import CompletionRecord
from workflow.report.figures import save_figure
from workflow.report.numbers import num, numbers_in


@dataclass
class Section:
    """What the section adds to the report: metrics.json key, figures [(png, caption)], HTML."""

    metrics: dict
    figs: list = field(default_factory=list)
    html: str = ""


def wanted(dem, force: bool | None) -> bool:
    """force True/False, or None: only for a paper-width cell (L = 60 d_p)."""
    if force is not None:
        return bool(force)
    return pc.applies(2 * dem.Lx * dem.scales.d_p, dem.scales.d_p)


def fig_W_locus(m: dict, curves: dict, out: Path) -> Path:
    """W(z): the run's erf fits and (2.1) fit beside the paper's; peak locus x_c(z) at the last time."""
    import matplotlib.pyplot as plt

    from continuum.profiles import band_width

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    Wc = curves["W"]
    if np.size(Wc["W"]):
        a.plot(Wc["z"], Wc["W"], "o", ms=3, color="0.4", label="run: erf fits W(z)")
    zz = np.linspace(0, max(Wc["H"], pc.PAPER_FIT["H"]), 200)
    f = m["fit"]["run"]
    a.plot(zz, band_width(zz - Wc["z0"], f["W_top"], f["H"], f["alpha"], 0.0), "C0-",
           label=f"run (2.1): W_top={f['W_top']:.3g}, H={f['H']:.3g}, alpha={f['alpha']:.3g}")
    p = m["fit"]["paper"]
    a.plot(zz, band_width(zz, p["W_top"], p["H"], p["alpha"], 0.0), "C3--",
           label=f"paper (2.1): W_top={p['W_top']:g}, H={p['H']:g}, alpha={p['alpha']:g}")
    for h in m["heights"]:
        a.axvline(h, color="0.8", lw=0.8)
    a.set_xlabel("z / d_p"); a.set_ylabel("W / d_p"); a.set_title("band width W(z)"); a.legend(fontsize=7)
    loc = m["peak_locus"]
    b.plot(np.asarray(loc["x_c_dem"], float), loc["z"], "ko", ms=3, label="DEM")
    b.plot(np.asarray(loc["x_c_paper_model"], float), loc["z_paper_model"], "C3-", label="paper model (C*=3.099)")
    b.plot(np.asarray(loc["x_c_calibrated"], float), loc["z"], "C0-", label="calibrated model")
    b.set_xlabel("x_c / d_p"); b.set_ylabel("z / d_p"); b.set_title(f"peak locus x_c(z), t*={m['t_max']:.1f}")
    b.legend(fontsize=7)
    return save_figure(fig, out)


def fig_trajectories(m: dict, curves: dict, out: Path) -> Path:
    """x_c(t*) at the paper's heights: DEM, paper model, calibrated model; the paper's x_c(72)."""
    import matplotlib.pyplot as plt

    fig, a = plt.subplots(figsize=(6.5, 4))
    t = curves["t"]
    for i, k in enumerate(curves["keys"]):
        c = f"C{i}"
        a.plot(t[1:], curves["xc_dem"][i][1:], "o", color=c, ms=4, label=f"DEM {k}")  # [0]: the baseline
        tf = curves["t_paper_fine"]
        a.plot(tf, curves["xc_paper_fine"][i], "--", color=c, label=f"paper model {k}")
        a.plot(t[1:], curves["xc_cal"][i][1:], "-", color=c, lw=1.2, label=f"calibrated {k}")
        if k in pc.PAPER_XC72:
            a.plot([pc.PAPER_T_MAX], [pc.PAPER_XC72[k]], "*", color=c, ms=10, mec="k",
                   label=f"paper: x_c(72) = {pc.PAPER_XC72[k]:g}")
    a.set_xlabel("t* (paper scale: t x 0.360 1/s)"); a.set_ylabel("x_c / d_p")
    a.set_title("peak trajectories against the paper"); a.legend(fontsize=6, ncol=2)
    return save_figure(fig, out)


def fig_profiles(m: dict, curves: dict, out: Path) -> Path:
    """Q(x)/Q0 at the last time at both heights: DEM (and its first window), paper model, calibrated."""
    import matplotlib.pyplot as plt

    keys = curves["keys"]
    fig, ax = plt.subplots(1, len(keys), figsize=(5 * len(keys), 3.4), squeeze=False)
    for a, k in zip(ax[0], keys):
        p = curves["profiles"][k]
        a.plot(p["x_dem"], p["Q_dem"], "k.", ms=3, label="DEM")
        a.plot(p["x_dem"], p["Q_dem_0"], color="0.7", lw=1, label="DEM first window")
        a.plot(p["x_paper"], p["Q_paper"], "C3--", lw=1, label="paper model")
        a.plot(p["x_paper"], p["Q_paper_smoothed"], "C3:", lw=1.2, label="paper model, CG kernel")
        a.plot(p["x_dem"], p["Q_cal"], "C0-", label="calibrated model")
        a.plot(p["x_dem"], p["Q_cal_smoothed"], "C0:", lw=1.2, label="calibrated, CG kernel")
        top = max(np.nanmax(p["Q_dem"]), np.nanmax(p["Q_cal"])) * 1.3
        if np.nanmax(p["Q_paper"]) > top:
            a.set_ylim(0, top)
            a.set_title(f"Q(x) at {k}, t*={m['t_max']:.1f} (paper model peak {np.nanmax(p['Q_paper']):.2g}: clipped)",
                        fontsize=9)
        else:
            a.set_title(f"Q(x) at {k}, t*={m['t_max']:.1f}", fontsize=9)
        a.set_xlabel("x / d_p"); a.set_ylabel("Q / Q0"); a.legend(fontsize=7)
    return save_figure(fig, out)


def _num(v) -> str:
    """A cell: a number as the report prints them (report/numbers.py), a string as HTML (the
    callers escape what they did not write)."""
    return v if isinstance(v, str) else num(v)


def _table(rows, header) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    body = "".join("<tr>" + "".join(f"<td>{_num(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{body}</table>"


def section_html(m: dict) -> str:
    """The section's text and tables from ``m`` = metrics.json's paper_comparison."""
    esc = html.escape
    f, p, C, cost = m["fit"]["run"], m["fit"]["paper"], m["C"], m["cost"]
    ph = m["per_height"]
    parts = [
        "<h2>Against the paper (Roy et al. 2021)</h2>",
        f"<p>Cell width {num(m['width_dp'])} d_p, sheared to t* = {num(m['t_max'])} ({num(m['t_max_s'], 's')}; "
        f"{numbers_in(m['time_scale']['note'])}; t* = {num(m['t_max_run_scale'])} on this run's own scale). "
        "x_c: thresholded centroid (4.1); DEM and calibrated model at the heights by linear interpolation "
        "between CG rows, threshold Q0_z (1 + eps_z) of the first CG window; paper model: the full model (3.1) "
        "with C* = 3.099 (paper convention), the paper's (2.1) fit, uniform Q0, 400 x 100 cells, at its grid "
        "rows nearest the heights. Peak widths and heights of the models are taken after smoothing them with "
        "the CG kernel (Gaussian, std 1 d_p along x), as the DEM field is; the raw ratios are listed too.</p>",
        _table([["W_top", f["W_top"], p["W_top"]], ["H (2.1)", f["H"], p["H"]], ["alpha", f["alpha"], p["alpha"]]]
               + [[f"W({v['z']:g})", v["W_run_fit"], v["W_paper_fit"]] for v in ph.values()],
               ["(2.1) fit (d_p; alpha: -)", "this run", "paper"]),
        _table([["C* (paper convention sqrt(2/pi) V/W)", C["calibrated_paper"], C["paper"]],
                ["C* (erf convention, = sqrt(2) x paper)", C["calibrated_erf"], C["paper"] * math.sqrt(2)],
                ["paper / calibrated", C["paper_over_calibrated"], None]],
               ["C* (-)", "calibrated on this run", "paper"]),
        _table([[k, v["x_c_tmax_dem"], v["x_c_tmax_paper_model"], v["x_c72_paper_reported"], v["x_c_tmax_calibrated"],
                 v["x_c_mean_rel_diff_dem_vs_paper_model"], v["x_c_mean_rel_diff_dem_vs_calibrated"]]
                for k, v in ph.items()],
               ["height (d_p)", "x_c(t_max) DEM (d_p)", "paper model, computed (d_p)", "paper, reported at t*=72 (d_p)",
                "calibrated model (d_p)", "mean |DEM - paper model| / paper model (-)",
                "mean |DEM - calibrated| / calibrated (-)"]),
        "<p>The paper's reported DEM behaviour (docs/model.md §5), each as a measured number against a "
        "stated rule:</p>",
        _table([[esc(k), v["value"], v["holds"], v.get("raw_ratio"), esc(v["rule"])]
                for k, v in m["criteria"].items()],
               ["claim", "measured (-)", "holds", "unsmoothed model (-)", "rule"]),
    ]
    rows = []
    if cost.get("dem_wall_s"):
        sp = cost.get("dem_speedup_vs_paper") or [None, None]
        rows.append(["DEM", f"{num(cost['dem_wall_s'], 's')} on {num(cost.get('dem_ranks'))} ranks "
                     f"({num(cost.get('dem_particle_steps_per_s'))} particle-steps/s)",
                     "6-7 days", f"{num(sp[0])}-{num(sp[1])}x" if sp[0] else "n/a"])
    rows.append(["continuum, paper parameters", f"{num(cost['paper_model_solve_s'], 's')} "
                 f"({numbers_in(cost['paper_model_solver'])})",
                 "30 min (Matlab)", f"{num(cost['paper_model_speedup_vs_paper'])}x"])
    if cost.get("paper_scheme"):
        s = cost["paper_scheme"]
        rows.append(["continuum, the paper's scheme (theta, dt = 1e-4)",
                     f"{num(s['projected_wall_s'], 's')} projected to {num(s['steps_to_t72'])} steps from "
                     f"{num(s['steps_timed'])} timed ({num(s['wall_s'], 's')})", "30 min (Matlab)",
                     f"{num(pc.PAPER_CONTINUUM_S / s['projected_wall_s'])}x"])
    rows.append(["continuum, calibrated", f"{num(cost['calibrated_model_solve_s'], 's')} "
                 f"({cost['calibrated_model_grid'][0]} x {cost['calibrated_model_grid'][1]})", "", ""])
    parts.append(_table(rows, ["cost", "wetshear (this machine)", "paper", "paper / wetshear"]))
    parts.append("<p>Costs are not like for like: the DEM runs with its own time step and periodic length "
                 "(dem/run.json), the paper's with t_c/50 and an unstated length.</p>")
    return "\n".join(parts)


def paper_section(dem, cal, rdir: Path, complete: CompletionRecord | None) -> Section:
    """Compute the comparison, write its figures into ``rdir`` and return the Section."""
    from workflow.atomic import json_safe

    res = pc.compare_with_paper(dem, cal, complete)
    m = json_safe(res.metrics)
    figs = [(fig_W_locus(m, res.curves, rdir / "paper_W_locus.png"),
             "against the paper: W(z) with both (2.1) fits; peak locus x_c(z) at the last time"),
            (fig_trajectories(m, res.curves, rdir / "paper_trajectories.png"),
             "against the paper: x_c(t*) at z = 3.6 and 5.4 (DEM, paper model, calibrated model)"),
            (fig_profiles(m, res.curves, rdir / "paper_profiles.png"),
             "against the paper: Q(x) at the last time at z = 3.6 and 5.4")]
    return Section(metrics=m, figs=figs, html=section_html(m))
