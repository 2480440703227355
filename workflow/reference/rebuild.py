# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear reference-report`: a scene's report and metrics rebuilt from its shipped data alone.

The shipped files (validation/SCENE/, workflow.reference.export), once they match the SHA-256
of their export.json (workflow.reference.verify), are laid out as a run in a
temporary directory (fields.h5 linked, the JSON records and timings copied: no DEM dumps,
restarts or logs), the stages after the calibration run on it (continuum, variants, study; the
shipped fit.json and calibration.json are used as they are), and the report is written into
runs/SCENE/report/ (RUNS_ROOT aware; the rest of runs/SCENE is not touched), with the "against
the paper" section whenever the shipped metrics have one.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from workflow import layout
from workflow.atomic import write_json
from workflow.records import MetricsRecord
from workflow.reference.rederive import stage_reference


def rebuild_report(ref: Path, out_run: Path, *, study: bool = True, variants: bool = True) -> dict:
    """Rebuild the report of the shipped ``ref`` into ``out_run``/report; returns
    {"index": path, "metrics": path, "wall_s": {stage: s}}."""
    from workflow.analysis.continuum_runs import run_calibrated
    from workflow.report.build import build_report

    ref, out_run = Path(ref), Path(out_run)
    walls = {}
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="wetshear-reference-") as where:
        # every file checked against export.json's SHA-256 first (workflow.reference.verify)
        run = stage_reference(Path(where), ref, scene=out_run.name)
        t0 = time.perf_counter()
        run_calibrated(run)
        walls["continuum"] = time.perf_counter() - t0
        if variants:
            from workflow.analysis.variants import write_variants
            t0 = time.perf_counter()
            write_variants(run)
            walls["variants"] = time.perf_counter() - t0
        if study:
            from workflow.analysis.study import run_study
            t0 = time.perf_counter()
            st = run_study(run, dem_runs=[])
            dsf = layout.dem_settings_file()     # as the pipeline's study stage passes it
            if dsf.exists():
                from workflow.analysis.dem_settings import summary_for_study
                st["dem_settings"] = summary_for_study(dsf, str(dsf.relative_to(layout.ROOT)))
            write_json(layout.study_file(run), st)
            walls["study"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        rdir = layout.report_dir(out_run)
        shipped = ref / "metrics.json"
        paper = True if shipped.exists() and MetricsRecord.from_json(shipped).paper_comparison is not None else None
        index = build_report(run, out_dir=rdir, paper=paper)
        walls["report"] = time.perf_counter() - t0
    walls["total"] = time.perf_counter() - t_all
    note = {"source": str(ref), "wall_s": walls,
            "note": "report rebuilt from the shipped reference data alone (workflow/reference/rebuild.py)"}
    write_json(rdir / "reference.json", note)
    return {"index": index, "metrics": rdir / layout.METRICS_NAME, "wall_s": walls}
