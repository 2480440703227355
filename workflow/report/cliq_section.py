# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's "C_liq" section (issue 12; docs/workflow.md "C_liq estimators", "Is C_liq constant?").

Two figures from calibration.json (and ensemble.json of the scene's seed runs when it exists):
the four estimates of C_liq* (field, drain, xc, micro; paper convention) with their errors, the
seed spread beside them and the paper's 3.099 as a line, on a log axis; and x_c at the run's last
window against C* (the ln C dependence that makes the paper's x_c-based calibration
ill-conditioned).  The paragraph states the measured reasons the paper's value may differ.
"""
from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from continuum import profiles as pr
from workflow.analysis.estimators import NAMES       # the registry: one list of names
from workflow.report.figures import save_figure
from workflow.report.numbers import num, numbers_in
from workflow.report.paper_section import Section

PAPER_C = pr.C_LIQ       # 3.099: Roy et al. 2021, paper convention

WHY = ("Why the paper's 3.099 may differ (measured on the shipped paper-width run, L_y = 8 d_p, 200 s of "
       "shear; docs/workflow.md \"Is C_liq constant?\" and \"Does the x_c fit's ill-conditioning explain "
       "the paper's 3.099?\"): the DEM's liquid mobility is not constant. Fitted on windows of shear time, "
       "the field estimator gives C* = 0.043 over 0-10 s, 0.036 over 0-20 s, 0.028 over 0-40 s and "
       "0.001-0.005 on the windows after 20 s, while the band-centre liquid drains to 0.57-0.63 Q0 by about 60 s "
       "and then re-wets a little (two seeds); a constant-C fit over a long run is dominated by those late windows. The "
       "burst-based micro estimate falls the same way: 0.06 after 6 s (tiny), 0.019 after 40 s (demo), "
       "0.0033 after 200 s (paper72), its rupture rate from 0.4-0.7 to 0.16 to 0.027 per unit strain. "
       "x_c(t) depends on C only through about ln C (second figure: 1.3-1.5 d_p per decade), so a fit to "
       "x_c, as the paper's, moves by tens of per cent to factors of 2 for a 0.3 d_p shift of x_c or a "
       "10 % change of W; but 3.099 would need the DEM's peak 2.5-2.8 d_p further out at t* = 72 than "
       "measured, far beyond those uncertainties: the DEMs differ, not only the fits.")


def fig_estimates(cal: dict, ens: dict | None, out: Path) -> Path:
    """C_liq* of each estimator with its error bar (log axis), the seed ensemble's mean +- std
    beside it, and the paper's value as a line."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    est = cal.get("estimators", {})
    for i, n in enumerate(NAMES):
        if n in est:
            c = est[n].get("C_liq")
            c = float(c) if c is not None else float("nan")
            e = est[n].get("C_liq_err")
            e = abs(float(e)) if e is not None and np.isfinite(float(e)) else 0.0
            if not (np.isfinite(c) and c > 0):      # migration into the band or none: unresolved, no point
                ax.annotate(f"{n}: unresolved\n(C* = {c:.2g})", (i, PAPER_C / 30), ha="center", fontsize=7,
                            color="C0")
                continue
            ax.errorbar([i - 0.1], [c], yerr=[[min(e, 0.95 * c)], [e]], fmt="o", color="C0", capsize=3,
                        label="this run" if i == 0 else None)
        if ens and n in ens.get("estimators", {}) and np.isfinite(ens["estimators"][n]["mean"]) \
                and ens["estimators"][n]["mean"] > 0:
            s = ens["estimators"][n]
            sd = s["std"] if np.isfinite(s["std"]) else 0.0
            ax.errorbar([i + 0.1], [s["mean"]], yerr=[[min(sd, 0.95 * s["mean"])], [sd]], fmt="s", color="C1",
                        capsize=3, label=f"seed ensemble (mean +- std, {s['n']} runs)" if i == 0 else None)
    ax.axhline(PAPER_C, color="C3", ls="--", label="paper, C* = 3.099")
    ax.set_yscale("log")
    ax.set_xticks(range(len(NAMES)), NAMES)
    ax.set_ylabel("C_liq* (paper convention)")
    ax.set_title("four estimators of C_liq*")
    ax.set_ylim(top=3 * PAPER_C)
    ax.legend(fontsize=7, loc="center right")
    return save_figure(fig, out)


def xc_vs_C_t72(dem, t_shear_s: float = 200.0, Cs=None) -> dict:
    """x_c (d_p) at t* = 72 (200 s of shear on the paper's time scale, workflow.analysis.
    paper_comparison) against C* (paper convention) at 0.45 H and 0.675 H: the full model (3.1),
    fast scheme, 60 x 24 cells, this run's W(z), uniform Q0, threshold Q0 (docs/model.md eq. (4.1)).  One
    solve at C = 1 on the scaled times C t (the paper's law scales with C: Q(t; C) = Q(C t; 1),
    only C gdot enters)."""
    from workflow.analysis.continuum_setup import build_setup, require_scaling, solve_setup
    from workflow.analysis.compare import default_heights, features, nearest_rows
    from workflow.records.heights import row_key

    Cs = np.geomspace(1e-3, 10.0, 13) if Cs is None else np.asarray(Cs, float)
    setup = build_setup(dem, nx=60, nz=24, convention="paper", initial="uniform")
    require_scaling(setup, "x_c(C) at t* = 72")
    t72 = float(dem.scales.time_to_nd(t_shear_s))
    Q = np.asarray(solve_setup(setup, np.concatenate([[0.0], Cs * t72]), C_liq=1.0, scheme="fast").Q)
    rows = nearest_rows(setup.z, default_heights(setup.H))
    out = {"C_liq": Cs.tolist(), "t_shear_s": t_shear_s, "t_star": 72.0}
    for r in rows:
        out[row_key(setup.z[r])] = np.asarray(features(setup.x, Q[1:, r], setup.Q0, 0.0)[0], float).tolist()
    return out


def fig_xc_vs_C(cal: dict, out: Path, t_star=None, curve72: dict | None = None) -> Path | None:
    """x_c at the run's last window against C* (log axis), from calibration.json's xc
    ``x_c_last_vs_C``; the fitted C* and the paper's as vertical lines."""
    import matplotlib.pyplot as plt

    xc = cal.get("estimators", {}).get("xc", {})
    curve = xc.get("x_c_last_vs_C")
    if not curve:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.6))
    C = np.asarray(curve["C_liq"], float)
    for key in [k for k in curve if k.startswith("z=")]:
        ax.plot(C, np.asarray(curve[key], float), "-o", ms=3, label=f"last window, {key} d_p")
    if curve72:
        for key in [k for k in curve72 if k.startswith("z=")]:
            ax.plot(curve72["C_liq"], curve72[key], "--s", ms=3, label=f"t* = 72 (uniform Q0), {key} d_p")
    ax.axvline(xc["C_liq"], color="C0", ls=":", label="xc estimate")
    ax.axvline(PAPER_C, color="C3", ls="--", label="paper 3.099")
    ax.set_xscale("log")
    ax.set_xlabel("C_liq* (paper convention)")
    ax.set_ylabel("x_c / d_p")
    when = f"t* = {t_star:.3g}" if t_star is not None else f"t = {curve['t']:.3g}"
    ax.set_title(f"x_c at the last window ({when}) against C*")
    ax.legend(fontsize=7)
    return save_figure(fig, out)


def cliq_section(cal: dict, rdir: Path, ens: dict | None = None, t_star=None, dem=None) -> Section:
    """The C_liq section: figures, a table of the estimates (and the seed spread) and the paragraph."""
    from workflow.analysis.ensemble import spread_text

    figs = [(fig_estimates(cal, ens, Path(rdir) / "cliq_estimators.png"),
             "C_liq*: the four estimators (paper convention), seed spread, the paper's 3.099")]
    curve72 = xc_vs_C_t72(dem) if dem is not None else None
    f2 = fig_xc_vs_C(cal, Path(rdir) / "cliq_xc_vs_C.png", t_star, curve72)
    if f2:
        figs.append((f2, "x_c at the last window against C*: the ln C dependence"))
    rows = []
    for n in NAMES:
        e = cal.get("estimators", {}).get(n)
        if e:
            spread = spread_text(ens, n) if ens else ""
            rows.append(f"<tr><td>{n}</td><td>{num(e['C_liq'])}</td><td>{num(e['C_liq_err'])}</td>"
                        f"<td>{numbers_in(spread) or '-'}</td></tr>")
    table = ("<table><tr><th>estimator</th><th>C<sub>liq</sub>* (–, paper convention)</th><th>fit error (–)</th>"
             "<th>over seeds (–)</th></tr>"
             + "".join(rows) + "</table>")
    warn = [f"{n}: {e['warning']}" for n, e in cal.get("estimators", {}).items() if e.get("warning")]
    body = ("<h2>C_liq</h2>" + table + "".join(f"<p><b>Warning</b>, {html.escape(w)}.</p>" for w in warn)
            + f"<p>{html.escape(WHY)}</p>")
    m = {n: cal["estimators"][n]["C_liq"] for n in NAMES if n in cal.get("estimators", {})}
    if curve72:
        m["x_c_t72_vs_C"] = curve72
    if ens:
        m["ensemble"] = {n: {k: v[k] for k in ("mean", "sem", "std", "min", "max", "n")}
                         for n, v in ens["estimators"].items()}
    return Section(metrics=m, figs=figs, html=body)
