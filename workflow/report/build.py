"""The validation report of one run: runs/S/report/index.html + metrics.json + *.png.

Self-contained: figures are PNG files next to index.html and also embedded (base64) in it,
no scripts, styles inline, so the page renders offline.  Everything is non-dimensional
(MODEL.md 2) unless a unit is given; the scales are listed in the page and in metrics.json.
"""
from __future__ import annotations

import base64
import html
import json
import math
import time
import warnings
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.atomic import atomic_path
from workflow.analysis.calibrate import regrid
from workflow.analysis.compare import compare_fields, height_key
from workflow.errors import UserError
from workflow.analysis.inputs import load, read_json
from workflow.analysis.continuum_runs import load_calibration, read_calibrated

STAGES = ("dem", "cg", "fit", "calibrate", "continuum", "study", "variants", "report")


def timings_dir(run: Path) -> Path:
    """Where the pipeline records each stage's wall time (timings/STAGE.json {"wall_s": s})."""
    return Path(run) / "timings"


def stage_walls(run: Path, cal: dict, cont: dict, study: dict | None) -> dict:
    """stage -> wall seconds: the pipeline's timings first, else what each output records."""
    out = {}
    # the pipeline's stages in order, then any further recorded ones (dem_NAME, cg_NAME, ... of
    # the other DEM sizes the study scores)
    extra = sorted(p.stem for p in timings_dir(run).glob("*.json") if p.stem not in STAGES)
    for st in (*STAGES, *extra):
        p = timings_dir(run) / f"{st}.json"
        if p.exists():
            try:
                out[st] = float(json.loads(p.read_text())["wall_s"])
            except (ValueError, KeyError, TypeError):
                pass
    c = layout.dem_complete(run)
    if "dem" not in out and c.exists():
        comp = json.loads(c.read_text())
        w = comp.get("wall_s", comp.get("wall_time_s"))
        if w is not None:
            out["dem"] = float(w)
    out.setdefault("calibrate", float(cal.get("wall_s", float("nan"))))
    out.setdefault("continuum", float(sum(cont["attrs"]["wall_s"].values())))
    if study is not None:
        out.setdefault("study", float(sum(t["wall_s"] for t in study["tiers"] if t["family"] != "dem")))
    return {k: v for k, v in out.items() if math.isfinite(v)}


def liquid_drift(run: Path):
    c = layout.dem_complete(run)
    if not c.exists():
        return None
    comp = json.loads(c.read_text())
    for k in ("liquid_drift_max_rel", "liquid_drift", "liquid_rel_drift", "liquid_drift_rel", "liquid_relative_drift"):
        if k in comp and comp[k] is not None:
            v = comp[k]
            if isinstance(v, dict):
                v = v.get("relative", v.get("max_rel", next(iter(v.values()), None)))
            try:
                return float(v)
            except (TypeError, ValueError):
                return None
    return None


def _clean(obj):
    """JSON-safe copy: numpy -> python, NaN/inf -> None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(float(obj)) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj


# ---------------------------------------------------------------------------------------
# figures
def _readable(tmp: Path) -> None:
    tmp.chmod(0o644)          # mkstemp makes 0600 files; a report is meant to be read


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90, bbox_inches="tight")
        _readable(tmp)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def fig_velocity(dem, out: Path, W_used=None):
    import matplotlib.pyplot as plt
    from continuum.profiles import band_width

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    vy = dem.raw.get("vy_m_s")
    if vy is not None:
        xs = dem.raw["x_full_m"] / dem.scales.d_p
        zs = dem.raw["z_m"] / dem.scales.d_p
        sheared = dem.raw["t_all_s"] > dem.raw["t_shear_s"]
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)          # rows above the bed are all NaN
            v = np.nanmean(vy[sheared], axis=0) if sheared.any() else vy[-1]
        v = v / dem.scales.velocity_m_s
        for h in (0.3 * dem.H, 0.55 * dem.H, 0.8 * dem.H):
            r = int(np.argmin(np.abs(zs - h)))
            (ln,) = a.plot(xs, v[r], ".", ms=3, label=f"DEM z={zs[r]:.2f}")
            if dem.W_z.size:
                W = float(np.interp(zs[r], dem.W_zz, dem.W_z))
                from scipy.special import erf
                a.plot(xs, 0.5 * dem.V * erf(xs / W), "-", color=ln.get_color(), lw=1)
        a.set_xlabel("x / d_p"); a.set_ylabel("v_y / (d_p gdot_c)"); a.legend(fontsize=7)
        a.set_title("v_y(x): DEM (dots) and erf fits")
    if dem.W_z.size:
        b.plot(dem.W_zz, dem.W_z, "o", ms=3, label="erf fits W(z)")
    zz = np.linspace(0, dem.H, 100)
    lab = f"(2.1): W_top={dem.W_top:.3g}, H={dem.H_fit:.3g}, alpha={dem.alpha:.3g}"
    b.plot(zz, band_width(zz - dem.z0, dem.W_top, dem.H_fit, dem.alpha, 0.0), "-",
           label=lab if dem.band_fit_ok else lab + " (rejected, see text)")
    if W_used is not None:
        b.plot(W_used[0], W_used[1], "k--", lw=1, label="W(z) used by the continuum model")
    b.set_ylim(0, 1.5 * max(float(np.max(dem.W_z)) if dem.W_z.size else dem.W_top, 1.0))
    b.set_xlabel("z / d_p"); b.set_ylabel("W / d_p"); b.legend(fontsize=7, loc="lower right")
    b.set_title("band width W(z)")
    return _save(fig, out)


def fig_fields(dem, Qc_dem, out: Path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.4), sharey=True, layout="constrained")
    ext = [0, dem.x[-1], dem.z[0], dem.z[-1]]
    qd, qc = dem.Q[-1] / dem.Q0, Qc_dem[-1] / dem.Q0
    lo, hi = np.percentile(np.concatenate([qd.ravel(), qc.ravel()]), [2, 98])
    for a, f, title in ((ax[0], qd, "DEM Q/Q0"), (ax[1], qc, "continuum Q/Q0")):
        im = a.imshow(f, origin="lower", extent=ext, aspect="auto", vmin=lo, vmax=hi, cmap="viridis")
        a.set_title(f"{title}, t={dem.t[-1]:.1f}"); a.set_xlabel("x / d_p")
    fig.colorbar(im, ax=ax[:2], shrink=0.8)
    d = qc - qd
    m = float(np.abs(d).max()) or 1.0
    im2 = ax[2].imshow(d, origin="lower", extent=ext, aspect="auto", cmap="RdBu_r", vmin=-m, vmax=m)
    ax[2].set_title("continuum - DEM (/Q0)"); ax[2].set_xlabel("x / d_p")
    fig.colorbar(im2, ax=ax[2], shrink=0.8)
    ax[0].set_ylabel("z / d_p")
    return _save(fig, out)


def fig_profiles(dem, cmp, cont, out: Path):
    import matplotlib.pyplot as plt

    hs = cmp["per_height"]
    fig, ax = plt.subplots(1, len(hs), figsize=(5 * len(hs), 3.4), squeeze=False)
    for a, (key, ph), hh in zip(ax[0], hs.items(), cont["heights"]):
        r = ph["row"]
        a.plot(dem.x, dem.Q[-1, r] / dem.Q0, "k.", ms=3, label="DEM")
        a.plot(dem.x, dem.Q[0, r] / dem.Q0, color="0.7", lw=1, label="DEM t=0")
        a.plot(dem.x, cmp["_Qc"][-1, r] / dem.Q0, "C0-", label="full 2D")
        a.plot(cont["x"], hh["Q_simplified"][-1] / dem.Q0, "C1--", label="simplified 1D")
        a.set_title(f"Q(x) at {key}, t={dem.t[-1]:.1f}"); a.set_xlabel("x / d_p"); a.set_ylabel("Q/Q0")
        a.legend(fontsize=7)
    return _save(fig, out)


def _xc(x, Q, q0, eps=0.0):
    from continuum.features import peak_location
    return np.asarray(peak_location(x, Q, q0, eps), float)


def fig_trajectories(dem, cmp, cont, out: Path):
    """x_c(t) and v_c(x_c) at the heights, t > 0 only (at t = 0 the excess is noise)."""
    import matplotlib.pyplot as plt
    from continuum.features import peak_velocity

    from continuum.features import accumulated_liquid

    fig, (a, p, b) = plt.subplots(1, 3, figsize=(15, 3.6))
    tf = cont["t_fine"]
    for i, ((key, ph), hh) in enumerate(zip(cmp["per_height"].items(), cont["heights"])):
        c = f"C{i}"
        td, xd = np.asarray(ph["t"])[1:], np.asarray(ph["x_c_dem"], float)[1:]
        a.plot(td, xd, "o", color=c, ms=4, label=f"DEM {key}")
        p.plot(td, np.asarray(ph["phi_dem"], float)[1:], "o", color=c, ms=4, label=f"DEM {key}")
        p.plot(td, np.asarray(ph["phi_cont"], float)[1:], "-", color=c, label=f"full 2D {key}")
        p.plot(tf[1:], np.asarray(accumulated_liquid(cont["x"], hh["Q_simplified"], hh["Q0"]))[1:], "--",
               color=c, lw=1, label=f"simplified {key}")
        rc = int(np.argmin(np.abs(cont["z"] - ph["z"])))
        curves = (("full 2D", "-", _xc(cont["x"], cont["Q_fine"][:, rc], ph["Q0"], ph["eps"])),
                  ("simplified", "--", _xc(cont["x"], hh["Q_simplified"], hh["Q0"])))
        for lab, ls, xc in curves:
            a.plot(tf[1:], xc[1:], ls, color=c, lw=1.2, label=f"{lab} {key}")
            ok = np.isfinite(xc)
            ok[0] = False
            if ok.sum() > 3:
                v = peak_velocity(tf[ok], xc[ok])
                b.plot(xc[ok][1:], v[1:], ls, color=c, label=f"{lab} {key}")
        okd = np.isfinite(xd)
        if okd.sum() > 2:
            b.plot(xd[okd], peak_velocity(td[okd], xd[okd]), "o", color=c, ms=3, label=f"DEM {key}")
    a.set_xlabel("t"); a.set_ylabel("x_c / d_p"); a.set_title("peak trajectories x_c(t)"); a.legend(fontsize=6)
    p.set_xlabel("t"); p.set_ylabel("phi / d_p"); p.set_title("accumulated liquid phi(t) (4.2)")
    p.legend(fontsize=6)
    b.set_xlabel("x_c / d_p"); b.set_ylabel("v_c"); b.set_title("peak velocity v_c(x_c)"); b.legend(fontsize=6)
    return _save(fig, out)


def fig_split(cont, out: Path):
    import matplotlib.pyplot as plt
    from continuum.analytic import peclet

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
    pe_at = {}
    for i, hh in enumerate(cont["heights"]):
        c = f"C{i}"
        x = cont["x"]
        a.plot(cont["t_fine"], _xc(x, hh["Q_simplified"], hh["Q0"]), "-", color=c, label=f"simplified z={hh['z']:.2f}")
        a.plot(cont["t_fine"], _xc(x, hh["Q_drift"], hh["Q0"]), ":", color=c, label="drift only")
        a.plot(cont["t_fine"], _xc(x, hh["Q_diffusion"], hh["Q0"]), "-.", color=c, label="diffusion only")
        pe = np.asarray(peclet(x, hh["W"]), float)
        b.plot(x, pe, color=c, label=f"Pe(x), W={hh['W']:.2f}")
        xl = _xc(x, hh["Q_simplified"][-1], hh["Q0"])
        if np.isfinite(xl):
            p = float(np.interp(xl, x, pe))
            pe_at[height_key(hh["z"])] = {"x_c": float(xl), "Pe": p}
            b.plot([xl], [p], "o", color=c)
    a.set_xlabel("t"); a.set_ylabel("x_c / d_p"); a.set_title("drift / diffusion split"); a.legend(fontsize=6)
    b.set_xlabel("x / d_p"); b.set_ylabel("Pe = D' xi"); b.set_title("local Peclet number (dot: x_c at last t)")
    b.legend(fontsize=7)
    _save(fig, out)
    return pe_at


def fig_locus(cmp, out: Path):
    import matplotlib.pyplot as plt

    fig, a = plt.subplots(figsize=(5, 3.6))
    pl = cmp["peak_locus"]
    a.plot(pl["x_c_dem"], pl["z"], "ko", ms=3, label="DEM")
    a.plot(pl["x_c_cont"], pl["z"], "C0-", label="continuum")
    a.set_xlabel("x_c / d_p"); a.set_ylabel("z / d_p"); a.set_title("peak locus x_c(z), last time"); a.legend()
    return _save(fig, out)


def fig_study(study, out: Path):
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    markers = {"analytic": "s", "simplified": "^", "full-fast": "o", "full-paper": "D", "dem": "*"}
    for row, q, qlab in ((0, "x_c", "x_c relative error"), (1, "profile", "profile RMS / Q0")):
        for a, key, title in ((axs[row, 0], "error_ref", "vs finest continuum"), (axs[row, 1], "error_dem", "vs DEM")):
            for i, t in enumerate(study["tiers"]):
                e = t[key][q]
                if e is None or not np.isfinite(e) or t["wall_s"] is None or not np.isfinite(t["wall_s"]):
                    continue
                a.loglog([max(t["wall_s"], 1e-5)], [max(e, 1e-6)], markers.get(t["family"], "o"),
                         color=f"C{i % 10}", label=t["tier"])
            a.set_ylabel(qlab); a.set_title(f"{q} {title} (errors < 1e-6 drawn at 1e-6)", fontsize=9)
            if row == 1:
                a.set_xlabel("wall time / s (this machine)")
    axs[0, 1].legend(fontsize=6, loc="center left", bbox_to_anchor=(1, 0.5))
    return _save(fig, out)


def fig_variants(variants, out: Path):
    import matplotlib.pyplot as plt

    fig, a = plt.subplots(figsize=(6, 3.6))
    names = list(variants["variants"])
    errs = [variants["variants"][n]["field_l2_error"] for n in names]
    a.bar(range(len(names)), errs, color=["0.5"] + [f"C{i}" for i in range(len(names) - 1)])
    a.set_xticks(range(len(names)), names, rotation=15, fontsize=7)
    a.set_ylabel("RMS(Q_cont - Q_DEM)/Q0, all t"); a.set_title("beyond the paper: DEM-continuum error")
    return _save(fig, out)


# ---------------------------------------------------------------------------------------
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


def build_report(run: Path) -> Path:
    """Write report/index.html, metrics.json and the PNGs of ``run``; returns index.html."""
    import matplotlib
    matplotlib.use("Agg")
    from workflow.analysis.study import study_file

    t_start = time.perf_counter()
    run = Path(run)
    dem = load(run)
    cal = load_calibration(run)
    cont = read_calibrated(run)
    sf = study_file(run)
    study = read_json(sf, "study") if sf.exists() else None
    vpath = layout.continuum_dir(run) / "variants.json"
    variants = read_json(vpath, "variants") if vpath.exists() else None

    Qc_dem = regrid(cont["Q"], cont["x"], cont["z"], dem.x, dem.z)
    if Qc_dem.shape != dem.Q.shape:
        raise UserError(f"{layout.continuum_dir(run)}/calibrated.h5: {Qc_dem.shape[0]} times but the DEM has "
                        f"{dem.Q.shape[0]}; rerun `wetshear calibrate RUN --continuum`")
    cmp = compare_fields(dem.x, dem.z, dem.t, dem.Q, Qc_dem, dem.Lx, H=dem.H)
    cmp["_Qc"] = Qc_dem
    rdir = layout.report_dir(run)
    rdir.mkdir(parents=True, exist_ok=True)
    figs = [(fig_velocity(dem, rdir / "velocity_W.png", (cal["z_rows"], cal["W_rows"])), "v_y(x) erf fits and W(z) with the (2.1) fit")]
    figs.append((fig_fields(dem, Qc_dem, rdir / "Q_fields.png"), "DEM and continuum Q(x, z) and their difference"))
    figs.append((fig_profiles(dem, cmp, cont, rdir / "profiles.png"), "profiles Q(x) at two heights, last time"))
    figs.append((fig_trajectories(dem, cmp, cont, rdir / "trajectories.png"), "x_c(t), phi(t) and v_c(x_c)"))
    pe = fig_split(cont, rdir / "split.png")
    figs.append((rdir / "split.png", "drift / diffusion split and Peclet number"))
    figs.append((fig_locus(cmp, rdir / "peak_locus.png"), "peak locus x_c(z)"))
    if study is not None:
        figs.append((fig_study(study, rdir / "speed_accuracy.png"), "speed-accuracy chart (log-log)"))
    if variants is not None:
        figs.append((fig_variants(variants, rdir / "variants.png"), "beyond the paper: C_liq(depth), gravity flux"))

    walls = stage_walls(run, cal, cont, study)
    study_rows = []
    if study is not None:
        for t in study["tiers"]:
            study_rows.append({"tier": t["tier"], "family": t["family"], "wall_s": t["wall_s"],
                               "x_c_rel_error": t["error_dem"]["x_c"], "phi_rel_error": t["error_dem"]["phi"],
                               "profile_l2_error": t["error_dem"]["profile"],
                               "x_c_rel_error_ref": t["error_ref"]["x_c"], "phi_rel_error_ref": t["error_ref"]["phi"],
                               "profile_l2_error_ref": t["error_ref"]["profile"]})
    walls["report"] = time.perf_counter() - t_start
    metrics = {
        "scene": run.name,
        "C_liq": cal["C_liq"], "C_liq_err": cal["C_liq_err"],
        "C_liq_m2": cal["C_liq_m2"], "C_liq_err_m2": cal["C_liq_err_m2"],
        "calibration_rms_residual": cal["fit"]["rms_residual"],
        "fit": {"W_top": dem.W_top, "H": dem.H_fit, "alpha": dem.alpha, **dem.fit_err,
                "band_fit_ok": dem.band_fit_ok, "band_fit_note": dem.band_fit_note,
                "profile_used": cal.get("profile", "fit21")},
        "Q0": dem.Q0, "V": dem.V,
        "heights": cmp["heights"],
        "x_c_rel_error": cmp["x_c_rel_error"], "phi_rel_error": cmp["phi_rel_error"],
        "profile_l2_error": cmp["profile_l2_error"],
        "peak_locus_rel_error": cmp["peak_locus"]["rel_error"], "field_l2_error": cmp["field_l2_error"],
        "continuum_mass_drift": float(np.max(np.abs(cont["mass"] / cont["mass"][0] - 1))),
        "liquid_drift": liquid_drift(run),
        "peclet": pe,
        "stage_wall_s": walls,
        "study": study_rows,
        "variants": variants["variants"] if variants else None,
        "scales": dem.scales.as_attrs(),
        "units": "non-dimensional (MODEL.md 2) unless the key ends in _m2/_s",
    }
    metrics = _clean(metrics)
    with atomic_path(rdir / "metrics.json") as tmp:
        tmp.write_text(json.dumps(metrics, indent=2) + "\n")
        _readable(tmp)
    page = render_html(run, metrics, cal, cmp, study, variants, figs)
    with atomic_path(rdir / "index.html") as tmp:
        tmp.write_text(page)
        _readable(tmp)
    return rdir / "index.html"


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


def render_html(run, m, cal, cmp, study, variants, figs) -> str:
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
    parts.append("<h2>Figures</h2>")
    parts += [_img(p, alt) for p, alt in figs]
    parts.append("<h2>Scales</h2>" + _table([[k, v] for k, v in m["scales"].items()], ["scale", "value"]))
    parts.append('<p>Numbers: <a href="metrics.json">metrics.json</a> (keys: docs/workflow.md).</p>')
    style = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}"
             "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;"
             "font-size:90%}figure{margin:1em 0}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>wetshear report {esc(run.name)}</title>"
            f"<style>{style}</style></head><body>" + "\n".join(parts) + "</body></html>\n")
