# SPDX-License-Identifier: GPL-2.0-or-later
"""Stage wall times of one run for the report (seconds, this machine).

The pipeline (workflow/pipeline.mk) records each stage's wall time in timings/STAGE.json as
``{"wall_s": s}``.  A stage without a timing file falls back to what its own output records
(dem/complete.json, calibration.json, calibrated.h5, study.json).  A timing file that cannot
be read is not dropped silently: it is listed in ``StageTimes.unreadable`` with its path and
the reason, and the report shows that list.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from workflow import layout
from workflow.records import CompletionRecord

#: the pipeline's stages in order (docs/workflow.md); each has a `wetshear` command of the same name
STAGES = ("dem", "cg", "fit", "calibrate", "continuum", "study", "variants", "report")


@dataclass
class StageTimes:
    """stage -> wall seconds, and the timing files that could not be read."""
    walls: dict[str, float] = field(default_factory=dict)
    unreadable: list[dict] = field(default_factory=list)   # {"stage", "path", "reason"}


def _read_timing(path: Path) -> float:
    """The wall_s of one timing file; ValueError with the reason when it is not a finite number."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON ({exc})") from None
    if not isinstance(data, dict) or "wall_s" not in data:
        raise ValueError('no "wall_s" field')
    v = data["wall_s"]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f'"wall_s" is not a finite number: {v!r}')
    return float(v)


def recorded_timings(run: Path) -> StageTimes:
    """The timing files of ``run``: the pipeline's stages in order, then any further ones
    (dem_NAME, cg_NAME, fit_NAME of the other DEM sizes the study scores), sorted."""
    out = StageTimes()
    extra = sorted(p.stem for p in layout.timings_dir(run).glob("*.json") if p.stem not in STAGES)
    for st in (*STAGES, *extra):
        p = layout.timing_file(run, st)
        if not p.exists():
            continue
        try:
            out.walls[st] = _read_timing(p)
        except ValueError as exc:
            out.unreadable.append({"stage": st, "path": str(p), "reason": str(exc)})
    return out


def stage_walls(run: Path, cal: dict, cont: dict, study: dict | None) -> StageTimes:
    """Wall seconds per stage: the pipeline's timing files first, else what each output records."""
    times = recorded_timings(run)
    out = times.walls
    c = layout.dem_complete(run)
    if "dem" not in out and c.exists():
        out["dem"] = float(CompletionRecord.from_json(c).wall_time_s)
    out.setdefault("calibrate", float(cal.get("wall_s", float("nan"))))
    out.setdefault("continuum", float(sum(cont["attrs"]["wall_s"].values())))
    if study is not None:
        out.setdefault("study", float(sum(t["wall_s"] for t in study["tiers"] if t["family"] != "dem")))
    times.walls = {k: v for k, v in out.items() if math.isfinite(v)}
    return times
