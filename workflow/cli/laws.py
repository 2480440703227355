# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear laws RUN [RUN ...] --calibrate-until T [--laws LIST]`: which transport law the runs
require (workflow.analysis.law_trial): every law fitted on the whole run and on the first T s,
scored on held-out windows, own seed and cross seed, in x_c and the band-centre liquid D(t), and
the simplest law within the tolerances selected.  Writes laws/laws.json into the first run's
folder (RUN: a run directory, a scene name or a shipped reference directory)."""
from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

from workflow import layout
from workflow.errors import UserError


def add_arguments(p) -> None:
    from continuum import laws

    p.add_argument("runs", nargs="+", metavar="RUN", help="runs of one material (seeds); the record goes into the first")
    p.add_argument("--calibrate-until", type=float, required=True, metavar="T",
                   help="seconds of shear the short calibrations use (the forecasts' held-out windows follow)")
    p.add_argument("--laws", default=",".join(laws.LAWS), metavar="LIST",
                   help=f"laws to try, simplest first (default: every law, {', '.join(laws.LAWS)})")
    p.add_argument("--bootstrap", type=int, default=100, help="bootstrap samples of each fit (default 100)")
    p.add_argument("--json", action="store_true", help="print the selection as JSON")


@contextlib.contextmanager
def stage_folder(run: Path, stage: str = "laws"):
    """Take ``stage``'s lock of ``run`` (workflow.locks.acquire: held until the command ends);
    when taking it or the block fails, the folders that taking the lock made (the run folder of a
    reference directory, its laws/) are removed again, so that a refused command leaves the runs
    root as it found it (docs/workflow.md, "One process per run folder, bad input, output files")."""
    from workflow.locks import acquire

    folder = layout.STAGE_DIRS[stage](run)
    made = [d for d in (folder, *folder.parents) if not os.path.lexists(d)]
    lk = None
    try:
        lk = acquire(run, stage)
        yield lk
    except BaseException:
        if lk is not None:
            lk.release()
        remove_made(made)
        raise


def remove_made(made: list) -> None:
    """rmdir each folder of ``made`` (innermost first) that is still empty: the folders a failed
    command made, and nothing it found."""
    for d in made:
        with contextlib.suppress(OSError):
            os.rmdir(d)


def run(args) -> int:
    from continuum import laws
    from workflow.analysis.law_trial import TrialRun, trial
    from workflow.atomic import dumps, write_json
    from workflow.cli.forecast import open_run, same_cell

    names = [n.strip() for n in args.laws.split(",") if n.strip()]
    if not names:
        raise UserError(f"--laws {args.laws!r}: give one or more laws ({', '.join(laws.LAWS)})")
    for n in names:
        try:
            laws.get(n)
        except laws.LawError as exc:
            raise UserError(f"--laws: {exc}") from None
    if len(set(names)) != len(names):
        raise UserError(f"--laws {args.laws!r}: a law is given twice")
    import math

    if not (math.isfinite(args.calibrate_until) and 0 < args.calibrate_until <= 1e6):
        raise UserError(f"--calibrate-until {args.calibrate_until:g}: give a finite number of seconds of shear "
                        "(0 .. 1e6)")
    if not 0 <= args.bootstrap <= 10000:
        raise UserError(f"--bootstrap {args.bootstrap}: must be 0 .. 10000")
    with contextlib.ExitStack() as stack:
        opened = []
        for a in args.runs:
            try:
                opened.append(open_run(a, stack))
            except OSError as exc:              # a name too long for the file system, a loop of links
                raise UserError(f"{layout.short(a)}: not a usable run argument ({exc.strerror or exc})") from None
        seen = {}
        for a, o in zip(args.runs, opened):     # by name and by folder (a link or a path to the same run)
            keys = {"name:" + o[1], "dir:" + os.path.realpath(o[0] if o[0] == o[2] else a)}
            twice = next((seen[k] for k in keys if k in seen), None)
            if twice is not None:
                raise UserError(f"laws: a run is given twice ({twice} and {a})")
            seen.update(dict.fromkeys(keys, a))
        for o in opened[1:]:
            try:
                same_cell(opened[0][0], o[0])
            except UserError as exc:            # its words are the forecast's (--calibrate-on)
                raise UserError("laws: " + str(exc).removeprefix("--calibrate-on: ").replace(
                    "a forecast needs", "the runs of one trial need")) from None
        out_run = opened[0][2]
        layout.check_inside(out_run)
        out = layout.laws_file(out_run)
        if out.is_dir() or out.parent.is_symlink() or (out.parent.exists() and not out.parent.is_dir()):
            raise UserError(f"{out}: {'is a directory' if out.is_dir() else 'its folder is not a folder of the run'}; "
                            "the law trial writes laws/laws.json (remove what is there)")
        stack.enter_context(stage_folder(out_run, "laws"))
        rec = trial([TrialRun(o[0], o[1]) for o in opened], float(args.calibrate_until), names,
                    n_boot=args.bootstrap, log=lambda m: print(m, file=sys.stderr, flush=True))
        rec["command"] = "wetshear laws " + " ".join(sys.argv[2:])
        write_json(out, rec)
    if args.json:
        print(dumps(rec["selection"], indent=2))
    else:
        print(f"wetshear laws: {rec['selection']['reason']}")
        print(out)
    return 0
