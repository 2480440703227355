# SPDX-License-Identifier: GPL-2.0-or-later
"""The wet-contact numbers N_c(z) of one wetshear run (coarse_grain.contacts).

Measured at the cg stage over the last MAX_SNAPSHOTS atoms snapshots after the start of
shearing (each with the bridges snapshot of the same timestep), on slabs of about one d_p over
the bed 0 <= z <= H_bed, free particles only; stored in cg/fields.h5 (/contacts) and read back
by the C_liq(depth) variant (workflow.analysis.variants), which so never reads the DEM dumps.
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from coarse_grain.bridges import BridgeColumns
from coarse_grain.contacts import ContactProfile, contact_profile, height_bins
from coarse_grain.dump_reader import DumpFormatError, Snapshot, iter_file
from workflow import layout
from workflow.records import RunRecord
from workflow.dem.deck import FREE_TYPE
from workflow.errors import UserError

MAX_SNAPSHOTS = 8


def _read_back(files: Sequence[str], stop) -> list[Snapshot]:
    """Snapshots of ``files`` (in time order) read from the last file backwards until
    ``stop(snapshots so far)`` holds (a snapshot cut short is skipped, see iter_file)."""
    found: list[Snapshot] = []
    for k in range(len(files) - 1, -1, -1):
        found = list(iter_file(files[k])) + found
        if stop(found):
            break
    return found


def sheared_pairs(atoms_files: Sequence[str], bridges_files: Sequence[str], t_shear: float, dt: float,
                  n: int = MAX_SNAPSHOTS) -> list[tuple[Snapshot, Snapshot]]:
    """(atoms, bridges) of the last ``n`` atoms snapshots with step dt > t_shear that have a
    bridges snapshot of the same timestep, in time order."""
    def sheared(snaps):
        return [s for s in snaps if s.step * dt > t_shear]

    atoms = sheared(_read_back(atoms_files, lambda f: len(sheared(f)) >= n))[-n:]
    if not atoms:
        return []
    first = atoms[0].step
    by_step = {s.step: s for s in _read_back(bridges_files, lambda f: bool(f) and f[0].step <= first)}
    return [(a, by_step[a.step]) for a in atoms if a.step in by_step]


def measure(run: Path, atoms_files: Sequence[str], bridges_files: Sequence[str],
            columns: BridgeColumns) -> ContactProfile | None:
    """N_c(z) of ``run`` from its dumps (SI slab edges), or None without a sheared snapshot."""
    rj = RunRecord.from_json(layout.run_json(run))
    t_shear, dt, H_bed, d_p = rj.require("shear_start_time", "dt", "H_bed", "d_p")
    pairs = sheared_pairs(atoms_files, bridges_files, t_shear, dt)
    if not pairs:
        return None
    edges = height_bins(H_bed / d_p) * d_p
    return contact_profile(pairs, edges, (FREE_TYPE,), columns)


def store(writer, run: Path, atoms_files: Sequence[str], bridges_files: Sequence[str],
          columns: BridgeColumns) -> None:
    """Measure N_c(z) of ``run`` and add it to the CG file being written (coarse_grain.hdf5.
    FieldWriter); nothing when the dumps hold no sheared snapshot."""
    try:
        prof = measure(run, atoms_files, bridges_files, columns)
    except DumpFormatError as exc:
        raise UserError(str(exc)) from None
    if prof is not None:
        writer.add_contacts(prof)


def read(run: Path) -> ContactProfile:
    """The N_c(z) the cg stage stored in cg/fields.h5; UserError when it holds none."""
    from coarse_grain.hdf5 import read_contacts

    path = layout.cg_file(run)
    try:
        prof = read_contacts(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: cannot read the wet-contact numbers ({exc})") from None
    if prof is None:
        raise UserError(f"{path}: no wet-contact numbers (/contacts): a dry run, or fields not made by "
                        "`wetshear cg RUN_DIR`")
    return prof
