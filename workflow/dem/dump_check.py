# SPDX-License-Identifier: GPL-2.0-or-later
"""A run's dumps checked against the run that wrote them, before the fields are made from them.

- The dump files' timesteps are run.json's ``dump_steps`` (shear) or ``burst.dump_steps``: a
  missing snapshot of a finished run, a stray file or another run's dump is refused with the
  timesteps named; an unfinished run may hold a prefix of them.
- Atoms and bridge dumps come in pairs (a wet run).
- ``expectation`` gives coarse_grain what every snapshot must hold: the run's atom count
  (complete.json) and its total liquid Q0 L L_y H_bed (run.json, docs/scenes.md "Liquid content
  Q0"), which a run conserves to 1e-12 (the runner stops beyond LIQUID_TOLERANCE): duplicated
  or missing atoms, a snapshot of another run in a window, missing film columns and bridge rows
  that contradict the atoms' shares (in a run without wall bridges: any share that is not half
  its pair bridges) are then errors, not silent fields.
"""
from __future__ import annotations

import re
from pathlib import Path

from coarse_grain.fields import RunExpectation
from workflow.dem.runner import LIQUID_TOLERANCE
from workflow.errors import UserError
from workflow.records import RunRecord

_STEP = re.compile(r"\.(\d+)\.txt(?:\.gz)?$")
#: the total-liquid tolerance of a snapshot: the runner's drift limit with a margin for the
#: dumps' 17-digit text and the kernel sums' round-off
LIQUID_RTOL = 10 * LIQUID_TOLERANCE


def file_step(path: str) -> int | None:
    m = _STEP.search(Path(path).name)
    return int(m.group(1)) if m else None


def _steps_text(steps) -> str:
    steps = sorted(steps)
    return ", ".join(str(s) for s in steps[:6]) + (f", ... ({len(steps)} in all)" if len(steps) > 6 else "")


def check_steps(paths: list[str], expected: list[int], *, complete: bool, what: str, where: str) -> None:
    """The timesteps of ``paths`` (from their names) against run.json's ``expected``."""
    found = {}
    for p in paths:
        s = file_step(p)
        if s is None:
            raise UserError(f"{p}: not a dump file name of the run (NAME.STEP.txt)")
        found[s] = p
    exp = set(int(s) for s in expected)
    extra = sorted(set(found) - exp)
    if extra:
        raise UserError(f"{where}: {len(extra)} {what} file(s) at timestep(s) {_steps_text(extra)} that run.json's "
                        f"dump steps do not list (stray files, or dumps of another run): {found[extra[0]]}")
    missing = sorted(exp - set(found))
    if missing and complete:
        raise UserError(f"{where}: {len(missing)} of the run's {len(exp)} {what} snapshots are missing "
                        f"(timesteps {_steps_text(missing)}); the run is finished, so they were deleted or moved")
    if missing and min(missing) < max(found, default=-1):
        raise UserError(f"{where}: {what} snapshots missing inside the run (timesteps {_steps_text(missing)}), "
                        "not only at its unfinished end")


def check_run_dumps(rj: RunRecord, complete, atoms: list[str], bridges: list[str] | None,
                    where: str) -> None:
    """The shear-stage dumps of a run against its run.json record ``rj`` (see the module
    docstring); ``complete`` its records.CompletionRecord, None while it runs."""
    steps = rj.dump_steps
    if not isinstance(steps, list) or not steps:
        raise UserError(f"{where}: run.json has no dump_steps to check the dumps against")
    check_steps(atoms, steps, complete=complete is not None, what="atoms", where=where)
    if rj.liquid_mode != "off" and bridges is None:
        raise UserError(f"{where}: the run has liquid (mode {rj.liquid_mode}) but no bridges dumps")
    if bridges:
        check_steps(bridges, steps, complete=complete is not None, what="bridges", where=where)
        a = {file_step(p) for p in atoms}
        b = {file_step(p) for p in bridges}
        if a != b:
            raise UserError(f"{where}: atoms and bridges dumps at different timesteps ({_steps_text(a ^ b)})")


def wall_bridges(deck: Path) -> bool | None:
    """Whether the run's LIGGGHTS input ``deck`` (dem/in.liggghts) gives a wall a cohesion model,
    i.e. whether liquid wall bridges can exist; None when the deck is missing or unreadable.  The
    shipped templates never do (docs/coarse_graining.md, "Liquid bookkeeping": the walls are glued
    particles, the safety walls have no cohesion), so every share is half its pair bridges."""
    try:
        text = Path(deck).read_text(errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) > 3 and words[0] == "fix" and words[3].startswith("wall/gran") and "cohesion" in words:
            return True
    return False


def expectation(rj: RunRecord, complete, source: str, *, first_atoms: int | None = None,
                walls: bool | None = None) -> RunExpectation:
    """What every snapshot of the run must hold (atom count, total liquid, shares equal to half
    the pair bridges when the run has no wall bridges); ``complete`` the run's
    records.CompletionRecord (None: an unfinished run, whose atom count is then its first
    snapshot's ``first_atoms``: a shear stage neither inserts nor loses atoms); ``walls``:
    wall_bridges() of its deck."""
    n_atoms = complete.atoms if complete is not None else first_atoms
    total = None
    if rj.liquid_mode != "off" and None not in (rj.Q0, rj.L, rj.L_y, rj.H_bed):
        total = rj.Q0 * rj.L * rj.L_y * rj.H_bed
    return RunExpectation(n_atoms=n_atoms, liquid_total=total, liquid_rtol=LIQUID_RTOL, source=source,
                          complete=complete is not None,
                          wall_bridges=None if total is None else walls)
