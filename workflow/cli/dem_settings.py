# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear dem-settings RUN [RUN ...]`: the DEM's speed-accuracy trade over scored DEM runs
(each run needs its cg, fit and calibrate stages): the seed spread of the baseline setting, each
other setting's difference from the finest one, and dem_settings.json for
`wetshear predict --dem-settings FILE --quantity C_liq --tolerance P` (docs/scenes.md, "The DEM's
speed-accuracy trade"; workflow.analysis.dem_settings).
`--from FILE` starts from the scored runs an earlier dem_settings.json holds, so that a new
setting is added without the old runs' DEM outputs (a RUN already in FILE is re-scored)."""
from __future__ import annotations

import math
import sys
from pathlib import Path

from workflow.errors import UserError

TABLE_KEYS = ("W_top", "alpha", "C_liq", "drain_late", "drain_late_z3.6", "drain_late_z5.4", "bridge_volume_dp3",
              "wet_contacts_per_particle", "liquid_drift_max_rel")


def add_arguments(p):
    p.add_argument("runs", nargs="*", metavar="RUN", help="DEM run directories or scene names (cg, fit and "
                   "calibrate done)")
    p.add_argument("--from", dest="from_file", metavar="FILE", help="a dem_settings.json whose scored runs "
                   "are kept (RUNs add to them; a RUN of the same name replaces its entry)")
    p.add_argument("--baseline", help="the baseline setting, SCENE-npN (default: the one with most seeds)")
    p.add_argument("--out", help="output JSON (default $WETSHEAR_RUNS/dem_settings.json)")
    p.add_argument("--figure", help="also write the figure (PNG) here")
    p.add_argument("--bridge-stride", type=int, default=1, help="use every N-th bridges dump (default 1)")
    p.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    p.add_argument("--json", action="store_true", help="print the document as JSON")


def _fmt(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}g}"


def markdown(doc: dict) -> str:
    """Three Markdown tables: per setting the mean (+- seed std) of each score; per setting the
    cost of each run; per setting on an axis the relative difference from the axis' reference,
    marked * when outside the seed spread (? when undetermined)."""
    keys = [k for k in TABLE_KEYS if k in doc["scores"]] + [k for k in doc["scores"]
                                                            if k.startswith("C_liq_") and k != "C_liq_field"]
    settings = sorted(doc["settings"].items())
    lines = ["| setting | axis | seeds | " + " | ".join(keys) + " |", "|" + "---|" * (len(keys) + 3)]
    for name, g in settings:
        cells = []
        for k in keys:
            s = g["scores"][k]
            d = 2 if k == "liquid_drift_max_rel" else 3
            cells.append(_fmt(s["mean"], d) + (f" +- {_fmt(s['std'], 2)}" if s["n"] > 1 else ""))
        lines.append(f"| {name} | {g['axis']} | {','.join(map(str, g['seeds']))} | " + " | ".join(cells) + " |")
    lines += ["", "| setting | particle-steps | wall s per run | M particle-steps/s per run | load (1 min) per run |",
              "|---|---|---|---|---|"]
    for name, g in settings:
        c = g["cost"]
        loads = ", ".join(_fmt(ld[0], 2) if ld else "-" for ld in c["load_avg_1_5_15"])
        walls = ", ".join(f"{w:.0f}" for w in c["wall_s"]["values"])
        rates = ", ".join(f"{r / 1e6:.2f}" for r in c["particle_steps_per_s"]["values"])
        lines.append(f"| {name} | {c['particle_steps']['mean']:.3g} | {walls} | {rates} | {loads} |")
    lines += ["", "| setting | against | " + " | ".join(keys) + " |", "|" + "---|" * (len(keys) + 2)]
    for name, g in settings:
        for axis, c in sorted(g.get("comparisons", {}).items()):
            if c["reference"] == name:
                continue
            cells = []
            for k in keys:
                d = c["scores"][k]
                mark = {True: "", False: " *", None: " ?"}[d["within_seed_spread"]]
                rel = d["rel"]
                cells.append(("-" if rel is None else f"{rel * 100:+.2g} %") + mark)
            lines.append(f"| {name} | {c['reference']} ({axis}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def read_scored_runs(path: Path) -> list[dict]:
    """The per-run scores (field 'runs') of the dem_settings.json ``path``; UserError naming the
    file and the entry when it is not one."""
    from workflow.analysis.dem_settings import SCHEMA
    from workflow.records import read_json

    where = f"--from {path}"
    doc = read_json(path, "DEM settings written by `wetshear dem-settings ... --out FILE`")
    if doc.get("schema") != SCHEMA:
        raise UserError(f"{where}: field 'schema' must be {SCHEMA!r}, got {doc.get('schema')!r}")
    runs = doc.get("runs")
    if not isinstance(runs, list) or not runs:
        raise UserError(f"{where}: field 'runs' missing or empty (written before --from existed?)")
    names = []
    for i, r in enumerate(runs):
        if not (isinstance(r, dict) and isinstance(r.get("run"), str) and isinstance(r.get("setting"), dict)
                and isinstance(r.get("seed"), int)):
            raise UserError(f"{where}: runs[{i}] lacks 'run' (text), 'seed' (integer) or 'setting' (object)")
        names.append(r["run"])
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise UserError(f"{where}: run {dup[0]!r} appears twice in field 'runs'")
    return runs


def run(args) -> int:
    from workflow import layout
    from workflow.analysis.dem_scores import score_run
    from workflow.analysis.dem_settings import build
    from workflow.atomic import dumps, json_safe, write_json
    from workflow.cli.args import output_file
    from workflow.cli.run_arg import resolve_run

    if args.bridge_stride < 1:
        raise UserError(f"--bridge-stride must be >= 1, got {args.bridge_stride}")
    if not args.runs and not args.from_file:
        raise UserError("give at least one RUN, or --from FILE")
    kept = read_scored_runs(Path(args.from_file)) if args.from_file else []
    output_file(args.out, "--out")
    output_file(args.figure, "--figure")
    dirs = [resolve_run(r, need=layout.calibration_file, what="calibration; run `wetshear calibrate RUN`")
            for r in args.runs]
    names = [d.name for d in dirs]
    if len(set(names)) != len(names):
        raise UserError(f"a run is given twice: {', '.join(sorted(n for n in set(names) if names.count(n) > 1))}")
    runs = [r for r in kept if r["run"] not in names]
    for r in kept:
        if r["run"] in names:
            print(f"dem-settings: {r['run']} of {args.from_file} is re-scored", file=sys.stderr)
    for d in dirs:
        print(f"dem-settings: scoring {d}", file=sys.stderr)
        runs.append(score_run(d, bridge_stride=args.bridge_stride))
    doc = build(runs, args.baseline)
    doc["runs"] = runs
    doc = json_safe(doc)
    out = Path(args.out) if args.out else layout.runs_root() / "dem_settings.json"
    write_json(out, doc)
    if args.figure:
        from workflow.report.dem_settings_figure import fig_dem_settings
        fig_dem_settings(doc, doc["runs"], Path(args.figure))
    if args.json:
        print(dumps(doc, indent=2))
    elif args.markdown:
        print(markdown(doc))
    else:
        print(markdown(doc))
        print(out)
    return 0
