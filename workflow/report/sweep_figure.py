# SPDX-License-Identifier: GPL-2.0-or-later
"""Figure of a parameter sweep (sweep.json, workflow.sweep.summary): every score (rows) against
every parameter (columns), the mean over seeds with its seed spread as error bars, the base
point filled black; a panel's title gives the elasticity d ln(score)/d ln(parameter) where its
sign is resolved beyond 2 sigma.  Values are placed by rank (a sweep's values are few and span
decades, and some are 0 or words), labelled with the value; a point of a --partial sweep none of
whose runs is scored keeps its place, labelled "(not run)", without markers."""
from __future__ import annotations

from pathlib import Path

from workflow.atomic import atomic_path
from workflow.sweep.summary import series as summary_series


def _label(v) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def fig_sweep(doc: dict, out: Path) -> Path:
    """Write the PNG ``out`` (atomically) from a sweep.json document."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = list(dict.fromkeys(p["parameter"] for p in doc["points"] if p["parameter"] is not None))
    keys = doc["score_keys"]
    if not params:                     # a partial sweep holding its base point alone
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, f"sweep around {doc['base']}: only the base point is finished", ha="center")
        with atomic_path(Path(out)) as tmp:
            fig.savefig(tmp, format="png", dpi=72)
        plt.close(fig)
        return Path(out)
    fig, axs = plt.subplots(len(keys), len(params), figsize=(2.1 * len(params) + 1, 1.45 * len(keys) + 1),
                            squeeze=False, sharey="row")
    for j, par in enumerate(params):
        base = next(p for p in doc["points"] if p["parameter"] is None)
        series = [(v, p, p is base) for v, p in summary_series(doc["points"], doc["base_values"], par)]
        for i, key in enumerate(keys):
            ax = axs[i][j]
            for k, (v, p, is_base) in enumerate(series):
                if not p.get("runs", True):   # a point of a --partial sweep none of whose runs is scored
                    continue
                m, s = p["scores"].get(key), p["spread"].get(key)
                if m is None:        # at the panel's foot, not on its scale: red an unresolved C, grey another gap
                    ax.plot([k], [0.03], "x", color="tab:red" if key.startswith("C_liq") else "0.6", ms=5,
                            transform=ax.get_xaxis_transform(), clip_on=False)
                    continue
                ax.errorbar([k], [m], yerr=[s or 0.0], fmt="o", color="k" if is_base else "tab:blue",
                            ms=3.5, capsize=2, lw=0.8)
            ax.set_xticks(range(len(series)))
            ax.set_xticklabels([_label(v) + ("" if p.get("runs", True) else "\n(not run)") for v, p, _ in series],
                               fontsize=6)
            ax.tick_params(axis="y", labelsize=6)
            el = doc["elasticities"].get(par, {}).get(key) or {}
            if el.get("resolved"):
                ax.set_title(f"e = {el['elasticity']:+.2f} ± {el['err']:.2f}", fontsize=6, color="tab:green")
            if j == 0:
                ax.set_ylabel(key, fontsize=7)
            if i == len(keys) - 1:
                ax.set_xlabel(par.split(".")[-1], fontsize=7)
    fig.suptitle(f"sweep around {doc['base']} ({doc['shear_s'] or 'base'} s of shear, seeds "
                 f"{', '.join(str(s) for s in doc['seeds'])})\nmean ± seed std; base point black; "
                 "red x = unresolved C_liq, grey x = not determined (the (2.1) fit); green: elasticity resolved beyond 2 sigma", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=72)
    plt.close(fig)
    return out


def fig_design(doc: dict, out: Path) -> Path:
    """A design's sweep.png: C_liq* (field) and W(3.6) of every point against each key of the box."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ranges = doc["design"]["ranges"]
    keys = (("C_liq_field", "C_liq* (field)"), ("W_z3.6", "W(3.6) / d_p"))
    fig, axes = plt.subplots(len(keys), len(ranges), figsize=(2.4 * len(ranges), 2.2 * len(keys)), squeeze=False)
    for j, r in enumerate(ranges):
        for i, (k, label) in enumerate(keys):
            ax = axes[i][j]
            for p in doc["points"]:
                v = (p.get("value") or {}).get(r["parameter"])
                y = p["scores"].get(k)
                if v is None or y is None:
                    continue
                ax.errorbar([v], [y], yerr=[p["spread"].get(k) or 0.0], fmt="s" if p["parameter"] == "holdout" else "o",
                            ms=3, color="C1" if p["parameter"] == "holdout" else "C0")
            if r["log"]:
                ax.set_xscale("log")
            if k.startswith("C_liq"):
                ax.set_yscale("log")
            ax.tick_params(labelsize=6)
            if i == len(keys) - 1:
                ax.set_xlabel(r["parameter"].split(".")[-1], fontsize=7)
            if j == 0:
                ax.set_ylabel(label, fontsize=7)
    fig.suptitle(f"design {doc['design']['kind']}:{doc['design']['n']} around {doc['base']} (held-out points orange)",
                 fontsize=8)
    fig.tight_layout()
    with atomic_path(Path(out)) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
    return Path(out)
