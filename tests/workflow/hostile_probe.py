# SPDX-License-Identifier: GPL-2.0-or-later
"""A hostile-input probe of every command (issue 19): every option of every `wetshear` command
(read from the parser itself, so a new option is probed too) with hostile values, run in this
process in a private runs root, each case ending in one of

- "refused": exit 2 with one line `wetshear CMD: error: ...` (or argparse's);
- "ran": exit 0 or 1 (a value that is valid after all);
- "TRACEBACK": any exception escaped (a defect), or more than one error line;
- "SLOW": still running after the case's time limit (a hostile value started long work).

    .venv/bin/python tests/workflow/hostile_probe.py [--limit N]    # prints the findings

Two modes: the commands given a run that does not exist (NO_RUN, ``probe()``: no case starts real
work, but an option is parsed only where the command reads it before the run), and the commands
that take a run given a staged, finished one (``probe(staged=RUN_FOLDER)``, issue 29: each
option is parsed and checked as it is in use, the others at valid values (STAGED_REQUIRED), so a
refusal must name the option it refuses).  The hostile paths stay inside the probe's sandbox: the
working directory is two folders deep in it, one per command (``../../x`` stays inside, and no
command finds the files of another's cases), and ``/etc/hostname``
stands for a file of the sandbox that is not the command's (a staged run's commands write).
"""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

#: values a hostile user gives an option
VALUES = ["-1", "0", "nan", "inf", "-inf", "1e308", "", "abc", "1,,2", "../../x", "/etc/hostname", "3,2,1",
          "1e-320", " ", "１", "999999999999999999999"]
#: the positional argument of a command that takes a run/scene: a name that does not exist, so
#: that no case starts real work
NO_RUN = "norun"
#: commands whose positional is a sub-command
SUB = {"dem": "run"}
#: commands whose optional positional selects a standalone mode: probed without it
STANDALONE = {"continuum", "cg"}
#: the commands that take a run (not a scene to run: `dem run`, `sweep`, `ensemble` would start a
#: DEM), probed on a staged run; export also takes its destination
RUN_COMMANDS = {"fit", "calibrate", "forecast", "forecast-trade", "laws", "study", "variants", "report", "predict",
                "dem-settings", "render", "export", "cg", "continuum"}
#: valid values of the options a command requires, given with every other option of a staged probe
STAGED_REQUIRED = {"predict": ["--tolerance", "0.1"], "forecast": ["--calibrate-until", "3"],
                   "forecast-trade": ["--T", "3"], "laws": ["--calibrate-until", "3"]}
#: the absolute path of VALUES, inside the sandbox of a probe
OUTSIDE_FILE = "/etc/hostname"


class _Slow(Exception):
    pass


def _alarm(*_):
    raise _Slow()


def cases(limit: int | None = None, run: str | None = None, dest: str | None = None) -> list[list[str]]:
    """Every case (an argv).  ``run``: the staged mode (see the module docstring): the commands of
    RUN_COMMANDS on ``run`` (export to ``dest``), each option beside STAGED_REQUIRED."""
    from workflow.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = []
    for name, p in sub.choices.items():
        if run is not None and name not in RUN_COMMANDS:
            continue
        if name in SUB:                     # dem run SCENE --opt
            p = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction)).choices[SUB[name]]
            head = [name, SUB[name]]
        else:
            head = [name]
        positionals = [a for a in p._actions if not a.option_strings and a.dest != "help"]
        if run is not None:
            pos = [run] + ([dest] if name == "export" else [])
        else:
            pos = [NO_RUN] if any(a.nargs in (None, "+") or (a.nargs == "?" and name not in STANDALONE)
                                  for a in positionals) else []
        required = STAGED_REQUIRED.get(name, []) if run is not None else []
        opts = [a for a in p._actions if a.option_strings and a.nargs != 0 and a.dest != "help"]
        for a in opts:
            flag = max(a.option_strings, key=len)
            rest = [] if flag in required else required
            for v in VALUES:
                out.append(head + pos + rest + [flag, v])
        for v in VALUES[:8]:                # hostile positionals themselves
            if positionals and run is None:
                out.append(head + [v])
    return out[:limit] if limit else out


def names_option(argv: list[str], line: str) -> bool:
    """Whether a refusal ``line`` of the case ``argv`` names the option it probes (its flag, as
    given or as argparse spells it), so that the user knows which value to change."""
    flag = argv[-2]
    return flag in line or flag.lstrip("-") in line


def run_case(argv: list[str], seconds: int = 10) -> tuple[str, str]:
    from workflow.cli.main import main

    err, outbuf = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(outbuf):
            try:
                rc = main(list(argv))
            except SystemExit as exc:
                rc = exc.code
    except _Slow:
        return "SLOW", ""
    except BaseException as exc:    # noqa: BLE001  (the probe's finding)
        return "TRACEBACK", f"{type(exc).__name__}: {exc}"[:300]
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip() and "warning" not in ln]
    if rc == 2:
        return ("refused", lines[0]) if len(lines) == 1 else ("TRACEBACK", " | ".join(lines)[:300])
    return "ran", f"exit {rc}"


def probe(limit: int | None = None, seconds: int = 10, staged: Path | None = None, commands=None) -> dict:
    """{case: (kind, detail)} of every case, in a private runs root and working directory.
    ``staged``: the staged mode, on a copy of the finished run folder ``staged`` (made afresh in
    the private runs root before each command's cases: a case that runs writes into it);
    ``commands``: only these."""
    import shutil

    from workflow.locks import release_all

    results = {}
    with tempfile.TemporaryDirectory(prefix="wetshear-probe-") as tmp:
        old_env, old_cwd = os.environ.get("WETSHEAR_RUNS"), os.getcwd()
        root = Path(tmp) / "runs"
        root.mkdir()
        os.environ["WETSHEAR_RUNS"] = str(root)
        outside = Path(tmp) / "etc" / "hostname"    # a file that is not the command's
        outside.parent.mkdir()
        outside.write_text("sandbox\n")
        run = Path(staged).name if staged is not None else None
        current = None
        try:
            for argv in cases(limit, run=run, dest=str(Path(tmp) / "export")):
                if commands is not None and argv[0] not in commands:
                    continue
                if argv[0] != current:      # per command: a fresh working directory (../../x stays in
                    current = argv[0]       # the sandbox) and, staged, a fresh copy of the run
                    work = Path(tmp) / "work" / current / "a" / "b"
                    work.mkdir(parents=True)
                    os.chdir(work)
                    if staged is not None:
                        shutil.rmtree(root / run, ignore_errors=True)
                        shutil.rmtree(Path(tmp) / "export", ignore_errors=True)
                        shutil.copytree(staged, root / run, symlinks=True)
                key = tuple(argv)
                if argv[0] == "export":                     # every case exports afresh
                    shutil.rmtree(Path(tmp) / "export", ignore_errors=True)
                argv = [str(outside) if a == OUTSIDE_FILE else a for a in argv]
                results[key] = run_case(argv, seconds)
                release_all()
        finally:
            os.chdir(old_cwd)
            if old_env is None:
                os.environ.pop("WETSHEAR_RUNS", None)
            else:
                os.environ["WETSHEAR_RUNS"] = old_env
    return results


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--seconds", type=int, default=10)
    ap.add_argument("--staged", type=Path, help="staged mode: a finished run folder (copied, not changed)")
    ap.add_argument("--commands", help="comma-separated: only these commands")
    a = ap.parse_args()
    res = probe(a.limit, a.seconds, staged=a.staged, commands=a.commands.split(",") if a.commands else None)
    kinds = {}
    for argv, (kind, detail) in res.items():
        if a.staged and kind == "refused" and not names_option(list(argv), detail):
            kind = "UNNAMED"
        kinds[kind] = kinds.get(kind, 0) + 1
        if kind in ("TRACEBACK", "SLOW", "UNNAMED"):
            print(kind, " ".join(repr(x) if (" " in x or not x) else x for x in argv), "->", detail)
    print(f"{len(res)} cases: " + ", ".join(f"{k} {n}" for k, n in sorted(kinds.items())))
