# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's figures (PNG, written atomically and readable; docs/workflow.md lists them).

Every figure function takes the loaded stage outputs and the output path and returns the
path.  Axes are non-dimensional (docs/model.md §2): lengths / d_p, time x gdot_c^s.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from continuum.grid import nearest
from workflow.report.numbers import numbers_in_text
from workflow.report.output import report_file


def save_figure(fig, path: Path) -> Path:
    """Write ``fig`` as a PNG (90 dpi) to ``path`` atomically (report_file) and close it."""
    import matplotlib.pyplot as plt

    with report_file(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def fig_velocity(dem, out: Path, W_used=None) -> Path:
    """v_y(x) at three heights with the erf fits; W(z) with the (2.1) fit and ``W_used`` = (z, W),
    the band width the continuum model used."""
    import matplotlib.pyplot as plt
    from scipy.special import erf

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
            r = nearest(zs, h)
            (ln,) = a.plot(xs, v[r], ".", ms=3, label=f"DEM z={zs[r]:.2f}")
            if dem.W_z.size:
                W = float(np.interp(zs[r], dem.W_zz, dem.W_z))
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
    return save_figure(fig, out)


def fig_fields(dem, Qc_dem, out: Path) -> Path:
    """DEM and continuum Q/Q0 (x, z) at the last time and their difference; ``Qc_dem`` is the
    continuum field regridded on the DEM grid (nt, nz, nx)."""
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
    return save_figure(fig, out)


def fig_profiles(dem, cmp, Qc_dem, cont, out: Path) -> Path:
    """Q(x)/Q0 at the comparison heights, last time: DEM, full 2D, simplified 1D."""
    import matplotlib.pyplot as plt

    hs = cmp["per_height"]
    fig, ax = plt.subplots(1, len(hs), figsize=(5 * len(hs), 3.4), squeeze=False)
    for a, (key, ph), hh in zip(ax[0], hs.items(), cont["heights"]):
        r = ph["row"]
        a.plot(dem.x, dem.Q[-1, r] / dem.Q0, "k.", ms=3, label="DEM")
        a.plot(dem.x, dem.Q[0, r] / dem.Q0, color="0.7", lw=1, label="DEM t=0")
        a.plot(dem.x, Qc_dem[-1, r] / dem.Q0, "C0-", label="full 2D")
        a.plot(cont["x"], hh["Q_simplified"][-1] / dem.Q0, "C1--", label="simplified 1D")
        a.set_title(f"Q(x) at {key}, t={dem.t[-1]:.1f}"); a.set_xlabel("x / d_p"); a.set_ylabel("Q/Q0")
        a.legend(fontsize=7)
    return save_figure(fig, out)


def _xc(x, Q, q0, eps=0.0):
    """Peak location x_c (4.1) of Q (..., nx) over the threshold q0 (1 + eps), as floats."""
    from continuum.features import peak_location

    return np.asarray(peak_location(x, Q, q0, eps), float)


def fig_trajectories(dem, cmp, cont, out: Path) -> Path:
    """x_c(t), phi(t) and v_c(x_c) at the heights, t > 0 only (at t = 0 the excess is noise)."""
    import matplotlib.pyplot as plt

    from continuum.features import accumulated_liquid, peak_velocity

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
        rc = nearest(cont["z"], ph["z"])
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
    return save_figure(fig, out)


def fig_split(cont, out: Path) -> Path:
    """x_c(t) of the simplified model and of its drift-only / diffusion-only parts; Pe(x) with the
    simplified model's last-time peak marked."""
    import matplotlib.pyplot as plt
    from continuum.analytic import peclet

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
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
            b.plot([xl], [float(np.interp(xl, x, pe))], "o", color=c)
    a.set_xlabel("t"); a.set_ylabel("x_c / d_p"); a.set_title("drift / diffusion split"); a.legend(fontsize=6)
    b.set_xlabel("x / d_p"); b.set_ylabel("Pe = D' xi"); b.set_title("local Peclet number (dot: x_c at last t)")
    b.legend(fontsize=7)
    return save_figure(fig, out)


def fig_locus(cmp, out: Path) -> Path:
    """Peak locus x_c(z) at the last time, DEM and continuum."""
    import matplotlib.pyplot as plt

    fig, a = plt.subplots(figsize=(5, 3.6))
    pl = cmp["peak_locus"]
    a.plot(pl["x_c_dem"], pl["z"], "ko", ms=3, label="DEM")
    a.plot(pl["x_c_cont"], pl["z"], "C0-", label="continuum")
    a.set_xlabel("x_c / d_p"); a.set_ylabel("z / d_p"); a.set_title("peak locus x_c(z), last time"); a.legend()
    return save_figure(fig, out)


def fig_study(study, out: Path) -> Path:
    """Speed-accuracy chart: wall time against the x_c and profile errors, vs the reference and the DEM."""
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
                         color=f"C{i % 10}", label=numbers_in_text(t["tier"]))
            a.set_ylabel(qlab); a.set_title(f"{q} {title} (errors < 1e-6 drawn at 1e-6)", fontsize=9)
            if row == 1:
                a.set_xlabel("wall time / s (this machine)")
    axs[0, 1].legend(fontsize=6, loc="center left", bbox_to_anchor=(1, 0.5))
    return save_figure(fig, out)


def fig_variants(variants, out: Path) -> Path:
    """RMS DEM-continuum error of the baseline and of each beyond-the-paper variant."""
    import matplotlib.pyplot as plt

    fig, a = plt.subplots(figsize=(6, 3.6))
    names = list(variants["variants"])
    errs = [variants["variants"][n]["field_l2_error"] for n in names]
    a.bar(range(len(names)), errs, color=["0.5"] + [f"C{i}" for i in range(len(names) - 1)])
    a.set_xticks(range(len(names)), names, rotation=15, fontsize=7)
    a.set_ylabel("RMS(Q_cont - Q_DEM)/Q0, all t"); a.set_title("beyond the paper: DEM-continuum error")
    return save_figure(fig, out)
