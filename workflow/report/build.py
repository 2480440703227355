"""The validation report of one run: runs/S/report/index.html + metrics.json + *.png.

Orchestration only: load the stage outputs, compare the calibrated continuum run with the DEM,
then figures (report/figures.py), stage wall times (report/timings.py), metrics
(report/metrics.py) and the page (report/html.py).  Self-contained: figures are PNG files next
to index.html and also embedded (base64) in it, no scripts, styles inline, so the page renders
offline.  Everything is non-dimensional (MODEL.md 2) unless a unit is given; the scales are
listed in the page and in metrics.json.
"""
from __future__ import annotations

import time
from pathlib import Path

from workflow import layout
from continuum.grid import regrid
from workflow.analysis.compare import compare_fields
from workflow.analysis.continuum_runs import load_calibration, read_calibrated
from workflow.analysis.inputs import load, read_json
from workflow.atomic import dumps
from workflow.errors import UserError
from workflow.report import figures as F
from workflow.report.html import render_html
from workflow.report.metrics import build_metrics
from workflow.report.output import report_file
from workflow.report.timings import stage_walls


def _figures(rdir: Path, dem, cal, cmp, Qc_dem, cont, study, variants) -> list[tuple[Path, str]]:
    """Write the PNGs into ``rdir``; [(path, caption), ...] in the page's order."""
    figs = [(F.fig_velocity(dem, rdir / "velocity_W.png", (cal["z_rows"], cal["W_rows"])),
             "v_y(x) erf fits and W(z) with the (2.1) fit"),
            (F.fig_fields(dem, Qc_dem, rdir / "Q_fields.png"), "DEM and continuum Q(x, z) and their difference"),
            (F.fig_profiles(dem, cmp, Qc_dem, cont, rdir / "profiles.png"), "profiles Q(x) at two heights, last time"),
            (F.fig_trajectories(dem, cmp, cont, rdir / "trajectories.png"), "x_c(t), phi(t) and v_c(x_c)"),
            (F.fig_split(cont, rdir / "split.png"), "drift / diffusion split and Peclet number"),
            (F.fig_locus(cmp, rdir / "peak_locus.png"), "peak locus x_c(z)")]
    if study is not None:
        figs.append((F.fig_study(study, rdir / "speed_accuracy.png"), "speed-accuracy chart (log-log)"))
    if variants is not None:
        figs.append((F.fig_variants(variants, rdir / "variants.png"),
                     "beyond the paper: C_liq(depth), gravity flux"))
    return figs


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
    extra = (paper_section(dem, load_calibration(run), rdir, read_json(cj, "DEM run summary") if cj.exists() else None)
             if wanted(dem, paper) else None)
    figs += extra.figs if extra else []
    from workflow.report.cliq_section import cliq_section, load_ensemble   # the four C_liq estimators
    cliq = cliq_section(cal, rdir, load_ensemble(layout.runs_root(), run.name), dem=dem)
    figs += cliq.figs
    from workflow.report.pictures import pictures_section     # DEM snapshots (OVITO), Q/Q0 animation
    pictures = pictures_section(run, rdir, dem, Qc_dem, cmp)

    times = stage_walls(run, cal, cont, study)
    times.walls["report"] = time.perf_counter() - t_start
    metrics = build_metrics(run, dem, cal, cmp, cont, times, study, variants)
    metrics["C_liq_estimators"] = cliq.metrics
    if extra:
        metrics["paper_comparison"] = extra.metrics
    with report_file(rdir / "metrics.json") as tmp:
        tmp.write_text(dumps(metrics, indent=2) + "\n")  # NaN/inf -> null
    page = render_html(run, metrics, cal, study, variants, figs,
                       sections=[pictures, cliq.html] + ([extra.html] if extra else []))
    with report_file(rdir / "index.html") as tmp:
        tmp.write_text(page)
    return rdir / "index.html"
