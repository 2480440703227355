# SPDX-License-Identifier: GPL-2.0-or-later
"""Figure of the forecast trade (workflow.analysis.forecast_trade): the DEM's peak trajectory
x_c(t) at each comparison height with the forecasts calibrated on its first T s (one line per T,
the whole-run fit dashed), the band-centre liquid D(t) beside them, and the worst x_c error
against T per estimator (own seeds solid, cross-seed dashed) with the seed spread as a band."""
from __future__ import annotations

import math
from pathlib import Path

from workflow.atomic import atomic_path


def fig_forecast(doc: dict, out: Path) -> Path:
    """Write the PNG ``out`` (atomically) from a forecast.json document."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig_d = doc["figure"]
    keys = list(fig_d["x_c_dem"])
    t = np.asarray(fig_d["t_star"], float)
    n = len(keys) + 2
    fig, axs = plt.subplots(1, n, figsize=(4.0 * n, 3.4), constrained_layout=True)
    whole = f"{fig_d['whole_run_T_s']:g}"
    Ts = list(fig_d["forecasts"])
    cmap = plt.get_cmap("viridis")
    colour = {T: ("k" if T == whole else cmap(i / max(len(Ts) - 1, 1) * 0.85)) for i, T in enumerate(Ts)}

    def label(T):
        return f"whole run ({float(T):.0f} s)" if T == whole else f"first {T} s"

    for ax, k in zip(axs, keys):
        ax.plot(t, fig_d["x_c_dem"][k], "o", color="0.4", ms=3, label=f"DEM {fig_d['target']}")
        for T in Ts:
            ax.plot(t, fig_d["forecasts"][T]["x_c"][k], "--" if T == whole else "-", color=colour[T], label=label(T))
        ax.set_xlabel("t* (paper scale)")
        ax.set_ylabel(f"x_c at {k} (d_p)")
        ax.set_title(f"peak trajectory, {k}", fontsize=9)
    axs[0].legend(fontsize=7)
    ax = axs[len(keys)]
    ax.plot(t, fig_d["D_dem"], "o", color="0.4", ms=3, label="DEM")
    for T in Ts:
        ax.plot(t, fig_d["forecasts"][T]["D"], "--" if T == whole else "-", color=colour[T], label=label(T))
    ax.set_xlabel("t* (paper scale)")
    ax.set_ylabel("band-centre Q/Q0")
    ax.set_title("band centre |x| < W/sqrt(2)", fontsize=9)
    ax = axs[-1]
    spread = [v for v in (doc.get("seed_spread") or {}).values() if v is not None and math.isfinite(v)]
    if spread:
        ax.axhspan(0, max(spread), color="0.85", lw=0, label="seed spread")
    ax.axhline(doc.get("goal", {}).get("error_max", 0.03), color="0.5", lw=0.8, ls=":", label="3 %")
    for i, (est, by_T) in enumerate(doc["x_c_error"].items()):
        pts = sorted((float(T), v) for T, v in by_T.items() if v is not None)
        cr = sorted((float(T), v) for T, v in doc["cross_seed"].get(est, {}).items() if v is not None)
        if pts:
            ax.plot(*zip(*pts), "o-", color=f"C{i}", label=f"{est}, own seed")
        if cr:
            ax.plot(*zip(*cr), "s--", color=f"C{i}", label=f"{est}, cross-seed")
    for r in doc.get("whole_run", []):
        ax.plot([r["T_s"]], [max(v for v in r["x_c_error"].values() if v is not None)],
                "k*" if r.get("kind", "own") == "own" else "kx", ms=8)
    ax.set_xscale("log")
    ticks = sorted({float(T) for by_T in doc["x_c_error"].values() for T, v in by_T.items() if v is not None})
    for w in sorted({float(r["T_s"]) for r in doc.get("whole_run", [])}):
        if all(abs(w / t - 1) > 0.15 for t in ticks):        # a label of its own unless it sits on a T
            ticks.append(w)
    ticks = sorted(ticks)
    ax.set_xticks(ticks, [f"{v:.0f}" for v in ticks], fontsize=7)
    ax.minorticks_off()
    ax.set_xlabel("calibrated on the first T s of shear")
    ax.set_ylabel("worst x_c error (heights, seeds)")
    ax.set_title("forecast error against DEM length (whole run: * own, x cross-seed)", fontsize=9)
    ax.legend(fontsize=6)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(out)
