# SPDX-License-Identifier: GPL-2.0-or-later
"""The validation report of one run: runs/S/report/index.html + metrics.json + *.png.

Orchestration only: load the stage outputs, compare the calibrated continuum run with the DEM,
then figures (report/figures.py), stage wall times (report/timings.py), metrics
(report/metrics.py) and the page (report/html.py).  Self-contained: figures are PNG files next
to index.html and also embedded (base64) in it, no scripts, styles inline, so the page renders
offline.  Everything is non-dimensional (docs/model.md §2) unless a unit is given; the scales are
listed in the page and in metrics.json.
"""
from __future__ import annotations

import time
from pathlib import Path

from workflow import layout
from continuum.grid import regrid
from workflow.analysis.compare import compare_fields
from workflow.analysis.continuum_runs import load_calibration, read_calibrated
from workflow.analysis.inputs import load
from workflow.atomic import dumps
from workflow.errors import UserError
from workflow.records import CompletionRecord, MetricsRecord, read_json
from workflow.report import figures as F
from workflow.report.html import render_html
from workflow.report.metrics import build_metrics
from workflow.report.output import report_file
from workflow.report.timings import stage_walls


def _figures(rdir: Path, dem, cal, cmp, Qc_dem, cont, study, variants) -> list[tuple[Path, str, str]]:
    """Write the PNGs into ``rdir``; [(path, title, what to look for), ...] in the page's order."""
    figs = [(F.fig_velocity(dem, rdir / "velocity_W.png", (cal["z_rows"], cal["W_rows"])),
             "The shear band: v_y(x) with its erf fits, and the band width W(z) with the eq. 2.1 fit",
             "The erf fits should pass through the DEM points at every height; W(z) grows from the floor "
             "W_min near the plate to W_top at the surface, and the continuum model uses the dashed curve."),
            (F.fig_fields(dem, Qc_dem, rdir / "Q_fields.png"),
             "Liquid content Q/Q0(x, z) at the last window: DEM, calibrated continuum and their difference",
             "The wet ridge beside the band should sit at the same place in both panels; the difference "
             "panel shows where the model holds too much (red) or too little (blue) liquid."),
            (F.fig_profiles(dem, cmp, Qc_dem, cont, rdir / "profiles.png"),
             "Profiles Q(x) at the two comparison heights, last window",
             "Compare the height and position of the peak and the dry trough at the band centre x = 0."),
            (F.fig_trajectories(dem, cmp, cont, rdir / "trajectories.png"),
             "Peak position x_c(t), accumulated liquid phi(t) and peak speed v_c(x_c) (docs/model.md eqs. (4.1), (4.2))",
             "The DEM points should lie on the full-model lines; the peak slows down as it moves out, so "
             "v_c falls with x_c."),
            (F.fig_split(cont, rdir / "split.png"),
             "Drift against diffusion (simplified model, docs/model.md §2) and the local Peclet number",
             "Where the drift-only and diffusion-only curves part from the simplified one tells which "
             "mechanism moves the peak; Pe near or above 1 at x_c means drift matters as much as diffusion."),
            (F.fig_locus(cmp, rdir / "peak_locus.png"),
             "Peak locus x_c(z) at the last window",
             "The peak lies further from the slit higher up, where the band is wider; the model's locus "
             "should follow the DEM's at every height.")]
    if study is not None:
        figs.append((F.fig_study(study, rdir / "speed_accuracy.png"),
                     "Speed against accuracy of every model tier (log-log)",
                     "The lower left corner is cheap and accurate: look for the cheapest tier whose error "
                     "is below the tolerance you need, against the finest continuum model and against the DEM."))
    if variants is not None:
        figs.append((F.fig_variants(variants, rdir / "variants.png"),
                     "Beyond the paper: C_liq(depth) and a gravity flux against the constant-C_liq baseline",
                     "A bar lower than the baseline's is a variant that describes the DEM better."))
    return figs


def law_metrics(run: Path, cal: dict) -> dict | None:
    """metrics.json "law": the calibration's transport law (when not the paper's) and the law
    trial's selection (laws/laws.json, when the run has one); None for a paper-law run without one."""
    law = (cal.get("setup") or {}).get("law") or "paper"
    trial = layout.laws_file(run)
    out = {}
    if law != "paper":
        out.update(name=law, params=(cal.get("setup") or {}).get("law_params") or {}, fit=cal.get("law_fit"))
    if trial.exists():
        doc = read_json(trial, "law trial; run `wetshear laws RUN`")
        sel = doc.get("selection") or {}
        out["selection"] = {"law": sel.get("law"), "best": sel.get("best"), "reason": sel.get("reason"),
                            "T_s": doc.get("T_s"), "runs": doc.get("runs"), "file": str(trial)}
    gf = layout.laws_dir(run) / "grounds.json"
    if gf.exists():                       # wetshear grounds: what the laws rest on, over the shear
        g = read_json(gf, "grounds; run `wetshear grounds RUN`")
        q = g.get("quarters") or []
        if q:
            out["grounds"] = {"nu_first": q[0].get("nu"), "nu_first_err": q[0].get("nu_err"),
                              "nu_last": q[-1].get("nu"), "nu_last_err": q[-1].get("nu_err"),
                              "k_centre": [r.get("k_centre") for r in q], "k_flank": [r.get("k_flank") for r in q],
                              "band_solid_fraction": g.get("band_solid_fraction"), "file": str(gf)}
    if out:
        out.setdefault("name", law)
    return out or None


def build_report(run: Path, *, out_dir: Path | None = None, paper: bool | None = None) -> Path:
    """Write report/index.html, metrics.json and the PNGs of ``run``; returns index.html.
    ``out_dir``: write there instead of runs/S/report; ``paper``: the "against the paper"
    section (report/paper_section.py; None: only for a paper-width cell)."""
    import matplotlib
    matplotlib.use("Agg")
    t_start = time.perf_counter()
    run = Path(run)
    dem = load(run)
    cal = load_calibration(run).to_json()
    cont = read_calibrated(run)
    sf = layout.study_file(run)
    study = read_json(sf, "study") if sf.exists() else None
    vf = layout.variants_file(run)
    variants = read_json(vf, "variants") if vf.exists() else None

    Qc_dem = regrid(cont["Q"], cont["x"], cont["z"], dem.x, dem.z)
    if Qc_dem.shape != dem.Q.shape:
        raise UserError(f"{layout.calibrated_file(run)}: {Qc_dem.shape[0]} times but the DEM has "
                        f"{dem.Q.shape[0]}; rerun `wetshear continuum RUN`")
    cmp = compare_fields(dem.x, dem.z, dem.t, dem.Q, Qc_dem, dem.Lx, H=dem.H)
    rdir = Path(out_dir) if out_dir is not None else layout.report_dir(run)
    rdir.mkdir(parents=True, exist_ok=True)
    figs = _figures(rdir, dem, cal, cmp, Qc_dem, cont, study, variants)
    from workflow.report.paper_section import paper_section, wanted
    cj = layout.dem_complete(run)
    complete = CompletionRecord.from_json(cj) if cj.exists() else None
    extra = (paper_section(dem, load_calibration(run), rdir, complete)
             if wanted(dem, paper) else None)
    figs += extra.figs if extra else []
    from workflow.analysis.ensemble import load_ensemble
    from workflow.report.cliq_section import cliq_section       # the four C_liq estimators
    cliq = cliq_section(cal, rdir, load_ensemble(layout.runs_root(), run.name), dem=dem)
    figs += cliq.figs
    from workflow.report.forecast_section import forecast_section   # how much DEM is enough
    ff = layout.forecast_trade_file(run)
    fc = forecast_section(read_json(ff, "forecast trade") if ff.exists() else None, rdir, run.name)
    figs += fc.figs if fc else []
    from workflow.report.pictures import pictures_section     # DEM snapshots (OVITO), Q/Q0 animation
    pictures = pictures_section(run, rdir, dem, Qc_dem, cmp)

    times = stage_walls(run, cal, cont, study)
    times.walls["report"] = time.perf_counter() - t_start
    metrics = build_metrics(run, dem, cal, cmp, cont, times, study, variants)
    metrics["C_liq_estimators"] = cliq.metrics
    from workflow.report.band_centre import band_centre       # D(t), scored beside x_c
    metrics["band_centre"] = band_centre(run, dem, load_calibration(run))
    metrics["law"] = law_metrics(run, cal)
    from workflow.report.lead import lead                      # what the run shows, in words
    head = lead(metrics, cmp, study, load_ensemble(layout.runs_root(), run.name), complete,
                forecast=fc.metrics["recommendation"] if fc else None)
    metrics["headline"] = head.headline
    if extra:
        metrics["paper_comparison"] = extra.metrics
    if fc:
        metrics["forecast"] = fc.metrics
        # the C_liq to use for prediction, beside the run's own whole-run fit ("C_liq")
        metrics["C_liq_prediction"] = fc.metrics["recommendation"]
    metrics = MetricsRecord.from_dict(metrics, rdir / layout.METRICS_NAME).to_json()   # checked by its record
    with report_file(rdir / layout.METRICS_NAME) as tmp:
        tmp.write_text(dumps(metrics, indent=2) + "\n")  # NaN/inf -> null
    page = render_html(run, metrics, cal, study, variants, figs,
                       sections=[pictures, cliq.html] + ([fc.html] if fc else []) + ([extra.html] if extra else []), lead=head.html)
    with report_file(rdir / layout.REPORT_PAGE_NAME) as tmp:
        tmp.write_text(page)
    return rdir / layout.REPORT_PAGE_NAME
