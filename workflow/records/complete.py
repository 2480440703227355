# SPDX-License-Identifier: GPL-2.0-or-later
"""dem/complete.json: a finished DEM run (written by workflow.dem.runner.completion_record)."""
from __future__ import annotations

from dataclasses import dataclass

from workflow.records.base import Record


@dataclass(frozen=True, kw_only=True)
class CompletionRecord(Record):
    """The DEM's wall time (s, all chunks), MPI ranks, atoms (free + glued), steps, its rate,
    the total liquid at the start (m^3) and the largest relative drift of it, the machine and
    the load it finished under, the code version and, for an adopted run, where it came from."""

    WHAT = "DEM completion record; run `wetshear dem run SCENE`"
    WRITTEN_WHEN_SET = ("adopted",)

    scene: str | None = None
    wall_time_s: float
    ranks: int | None = None
    atoms: int
    n_free: int | None = None
    steps: int | None = None
    particle_steps_per_s: float | None = None
    chunks: int | None = None
    liquid_reference_m3: float | None = None
    liquid_drift_max_rel: float | None
    finished_utc: str | None = None
    seed: int | None = None
    machine: dict | None = None
    code: dict | None = None
    adopted: dict | None = None        # `wetshear dem adopt`: the deck folder it took the run from
