"""Paths inside runs/SCENE/dem/ that only the DEM runner uses (the shared ones are in layout.py)."""
from __future__ import annotations

from pathlib import Path

from workflow.layout import dem_dir


def chunks_dir(run: Path) -> Path:
    """Rendered LIGGGHTS input of each chunk: chunk.NNN.liggghts."""
    return dem_dir(run) / "chunks"


def chunk_input(run: Path, index: int) -> Path:
    return chunks_dir(run) / f"chunk.{index:03d}.liggghts"


def logs_dir(run: Path) -> Path:
    return dem_dir(run) / "logs"


def chunk_log(run: Path, index: int) -> Path:
    return logs_dir(run) / f"chunk.{index:03d}.log"


def restarts_dir(run: Path) -> Path:
    return dem_dir(run) / "restarts"


def chunk_restart(run: Path, index: int) -> Path:
    """Restart file written at the end of chunk `index` (the checkpoint)."""
    return restarts_dir(run) / f"chunk.{index:03d}.restart"


def thermo_dir(run: Path) -> Path:
    return dem_dir(run) / "thermo"


def chunk_thermo(run: Path, index: int) -> Path:
    return thermo_dir(run) / f"chunk.{index:03d}.txt"


def thermo_file(run: Path) -> Path:
    """All thermo rows of the run (columns: workflow.dem_input.THERMO_COLUMNS)."""
    return dem_dir(run) / "thermo.txt"


def state_file(run: Path) -> Path:
    """Runner state: scene digest, chunks done, liquid reference (for --resume)."""
    return dem_dir(run) / "state.json"


def glued_file(run: Path) -> Path:
    return dem_dir(run) / "glued.liggghts"


def settled_file(run: Path) -> Path:
    """Free particles after settling (id type x y z), written by the last settle chunk."""
    return dem_dir(run) / "settled.txt"
