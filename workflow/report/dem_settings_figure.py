# SPDX-License-Identifier: GPL-2.0-or-later
"""Figure of the DEM's speed-accuracy trade (workflow.analysis.dem_settings): every score against
the DEM work (particle-steps) per setting, each run a small dot, the setting's mean a marker,
and the baseline's seed spread (mean +- std, and +- 2 std) as horizontal bands; a last panel
with the band-centre drain curves Q/Q0 over the bulk against t*."""
from __future__ import annotations

import math

from pathlib import Path

from workflow.atomic import atomic_path

PANELS = (("C_liq", "C* (field fit)"), ("C_liq_drain", "C* (drain)"), ("C_liq_xc", "C* (x_c)"),
          ("C_liq_micro", "C* (micro)"), ("W_top", "W_top (d_p)"), ("alpha", "alpha"),
          ("drain_late", "band-centre Q/Q0, late"), ("bridge_volume_dp3", "mean bridge volume (d_p^3)"),
          ("wet_contacts_per_particle", "wet contacts per particle"))
MARKERS = {"baseline": "o", "dt": "s", "L_y": "^", "ranks": "D"}


def fig_dem_settings(doc: dict, runs: list[dict], out: Path) -> Path:
    """Write the PNG ``out`` (atomically) from a dem_settings document and its scored runs."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    settings, base = doc["settings"], doc["baseline"]
    by_run = {r["run"]: r for r in runs}
    panels = [(k, lab) for k, lab in PANELS if k in doc["scores"]]
    n = len(panels) + 1
    ncol = 4 if n > 6 else 3
    nrow = -(-n // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.3 * nrow), constrained_layout=True)
    axs = axs.ravel()
    colors = {name: f"C{i}" for i, name in enumerate(sorted(settings))}
    for ax, (key, label) in zip(axs, panels):
        b = settings[base]["scores"][key]
        if b["n"] > 1:
            ax.axhspan(b["mean"] - 2 * b["std"], b["mean"] + 2 * b["std"], color="0.9", lw=0)
            ax.axhspan(b["mean"] - b["std"], b["mean"] + b["std"], color="0.8", lw=0)
        ax.axhline(b["mean"], color="0.5", lw=0.8)
        for name, g in sorted(settings.items()):
            cost = g["cost"]["particle_steps"]["mean"]
            s = g["scores"][key]
            axis = g["axis"] if not g["axis"].startswith("other") else "other"
            vals = [v for v in s["values"] if v is not None and math.isfinite(v)]   # runs that gave the score
            ax.plot([cost] * len(vals), vals, ".", color=colors[name], ms=4)
            err = s["se"] if s["n"] > 1 else None
            ax.errorbar(cost, s["mean"], yerr=err, fmt=MARKERS.get(axis, "x"), color=colors[name],
                        ms=6, capsize=3, label=f"{name} ({s['n']})")
        ax.set_xscale("log")
        costs = sorted({g["cost"]["particle_steps"]["mean"] for g in settings.values()})
        ax.set_xticks(costs, [f"{c / 1e9:.2g}" for c in costs], fontsize=7)
        ax.minorticks_off()
        ax.set_xlabel("DEM work (1e9 particle-steps)")
        ax.set_ylabel(label)
    ax = axs[len(panels)]
    for name, g in sorted(settings.items()):
        for k, rn in enumerate(g["runs"]):
            r = by_run.get(rn)
            if r and "drain" in r:
                ax.plot(r["t_star"], r["drain"]["bulk"], "-", color=colors[name], lw=1,
                        label=name if k == 0 else None)
    ax.set_xlabel("t*")
    ax.set_ylabel("band-centre Q/Q0 (bulk)")
    ax.legend(fontsize=7)
    for a in axs[len(panels) + 1:]:
        a.axis("off")
    h, lab = axs[0].get_legend_handles_labels()
    axs[0].legend(h, lab, fontsize=7, title=f"setting (seeds); band: {base} +-1, 2 std", title_fontsize=7)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
    return out
