# SPDX-License-Identifier: GPL-2.0-or-later
"""The closure's figure: leave-one-out predictions against the measured seed means, per score."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def fig_closure(doc: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n, t in doc["targets"].items() if "loo" in t]
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(3.2 * max(len(names), 1), 3.2), squeeze=False)
    for ax, n in zip(axes[0], names):
        t = doc["targets"][n]
        f = (lambda v: np.exp(v)) if t["kind"] == "log" else (lambda v: np.asarray(v))
        for key, mark, label in (("loo", "o", "left out"), ("holdout", "s", "held out")):
            rows = t[key]["points"]
            if not rows:
                continue
            obs = f(np.array([r["observed"] for r in rows]))
            pred = f(np.array([r["predicted"] for r in rows]))
            ax.plot(obs, pred, mark, ms=4, label=label, alpha=0.8)
        lims = ax.get_xlim()
        ax.plot(lims, lims, "k-", lw=0.6)
        if t["kind"] == "log":
            ax.set_xscale("log")
            ax.set_yscale("log")
        frac = t["loo"].get("fraction_within_2_seed_sigma")
        ax.set_title(f"{n}" + (f" (LOO {100 * frac:.0f} % within 2 sigma)" if frac is not None else ""), fontsize=8)
        ax.set_xlabel("measured (seed mean)", fontsize=8)
        ax.set_ylabel("closure", fontsize=8)
        ax.legend(fontsize=6)
    fig.tight_layout()
    from workflow.atomic import atomic_path

    with atomic_path(Path(out)) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(out)
