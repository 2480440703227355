# SPDX-License-Identifier: GPL-2.0-or-later
"""The tables of a sweep (sweep.json) that docs/sensitivity.md quotes, generated from the data
(tests/workflow/test_sensitivity_docs.py keeps the docs' copies equal to the shipped file):

- ``points_table``: every point's scores, mean ± seed std (n seeds), with its migration
  direction; an unresolved C_liq as "unresolved";
- ``elasticity_table``: d ln(score) / d ln(parameter) where resolved beyond 2 sigma, per
  parameter and score, "·" where not resolved, blank where not computable.

- ``cost_table``: every run's DEM wall time and the load it ran under.

    python -m workflow.report.sweep_tables SWEEP.json [points|elasticities|cost]
"""
from __future__ import annotations

import math

def columns(doc: dict) -> list[str]:
    """The score columns of the tables: every score of sweep.json's ``score_keys``, in its order
    (the sweep's scores, one C_liq per estimator of the registry: workflow.sweep.scores.SCORES), so
    that no score the sweep measured is left out of a table."""
    return list(doc["score_keys"])


def _fmt(m, s, key: str = "") -> str:
    """mean ± seed std; a C_liq no seed resolves is "unresolved", another missing score "–"
    (e.g. a (2.1) fit that is not determined)."""
    if m is None or not math.isfinite(m):
        return "unresolved" if key.startswith("C_liq") else "–"
    return f"{m:.3g}" + (f" ± {s:.2g}" if s is not None and math.isfinite(s) else "")


def _value(v) -> str:
    return "base" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))


def _ordered(doc: dict) -> list[dict]:
    """Base first, then each parameter's points in value order."""
    base = [p for p in doc["points"] if p["parameter"] is None]
    rest = [p for p in doc["points"] if p["parameter"] is not None]
    rest.sort(key=lambda p: (p["parameter"], not isinstance(p["value"], (int, float)),
                             p["value"] if isinstance(p["value"], (int, float)) else str(p["value"])))
    return base + rest


def points_table(doc: dict) -> str:
    cols = columns(doc)
    lines = ["| parameter | value | seeds | direction of Q / of Q/phi | " + " | ".join(cols) + " |",
             "|---|---|---|---|" + "---|" * len(cols)]
    for p in _ordered(doc):
        par = "base" if p["parameter"] is None else p["parameter"].split(".")[-1]
        seeds = ",".join(str(s) for s in p["seeds"])
        cells = [_fmt(p["scores"].get(c), p["spread"].get(c), c) for c in cols]
        ways = (f"{p['direction']} / {p.get('saturation_direction')}" if p.get("runs") or "runs" not in p
                else "not run (seeds " + ",".join(str(s) for s in p.get("seeds_not_finished", [])) + ")")
        lines.append(f"| {par} | {_value(p['value'])} | {seeds} | {ways} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def elasticity_table(doc: dict) -> str:
    cols = columns(doc)
    lines = ["| parameter (base value) | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for par, by in doc["elasticities"].items():
        cells = []
        for c in cols:
            e = by.get(c) or {}
            if e.get("elasticity") is None:
                cells.append("")
            elif e.get("resolved"):
                cells.append(f"{e['elasticity']:+.2f} ± {e['err']:.2f}")
            else:
                cells.append("·")
        lines.append(f"| {par.split('.')[-1]} ({_value(doc['base_values'].get(par))}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def cost_table(doc: dict) -> str:
    """Each point's DEM runs: seed, wall time (1 rank) and the machine's load when it finished."""
    lines = ["| point | seed | DEM wall time (s, 1 rank) | particle-steps | load (1, 5, 15 min) at the end |",
             "|---|---|---|---|---|"]
    for p in _ordered(doc):
        for seed, c in zip(p["seeds"], p.get("cost") or []):
            if not c:
                continue
            load = ", ".join(f"{v:.1f}" for v in (c.get("load_avg_1_5_15") or []))
            lines.append(f"| {p['name']} | {seed} | {c['wall_s']:.0f} | {c['particle_steps']:.3g} | {load} |")
    return "\n".join(lines)


TABLES = {"points": points_table, "elasticities": elasticity_table, "cost": cost_table}


if __name__ == "__main__":
    import json
    import sys
    from pathlib import Path

    which = sys.argv[2] if len(sys.argv) > 2 else "points"
    print(TABLES[which](json.loads(Path(sys.argv[1]).read_text())))
