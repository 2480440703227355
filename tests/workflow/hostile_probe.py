# SPDX-License-Identifier: GPL-2.0-or-later
"""A hostile-input probe of every command (issue 19): every option of every `wetshear` command
(read from the parser itself, so a new option is probed too) with hostile values, run in this
process in a private runs root, each case ending in one of

- "refused": exit 2 with one line `wetshear CMD: error: ...` (or argparse's);
- "ran": exit 0 or 1 (a value that is valid after all);
- "TRACEBACK": any exception escaped (a defect), or more than one error line;
- "SLOW": still running after the case's time limit (a hostile value started long work).

    .venv/bin/python tests/workflow/hostile_probe.py [--limit N]    # prints the findings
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


class _Slow(Exception):
    pass


def _alarm(*_):
    raise _Slow()


def cases(limit: int | None = None) -> list[list[str]]:
    from workflow.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = []
    for name, p in sub.choices.items():
        if name in SUB:                     # dem run SCENE --opt
            p = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction)).choices[SUB[name]]
            head = [name, SUB[name]]
        else:
            head = [name]
        positionals = [a for a in p._actions if not a.option_strings and a.dest != "help"]
        pos = [NO_RUN] if any(a.nargs in (None, "+") or (a.nargs == "?" and name not in STANDALONE)
                              for a in positionals) else []
        opts = [a for a in p._actions if a.option_strings and a.nargs != 0 and a.dest != "help"]
        for a in opts:
            flag = max(a.option_strings, key=len)
            for v in VALUES:
                out.append(head + pos + [flag, v])
        for v in VALUES[:8]:                # hostile positionals themselves
            if positionals:
                out.append(head + [v])
    return out[:limit] if limit else out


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


def probe(limit: int | None = None, seconds: int = 10) -> dict:
    """{case: (kind, detail)} of every case, in a private runs root and working directory."""
    from workflow.locks import release_all

    results = {}
    with tempfile.TemporaryDirectory(prefix="wetshear-probe-") as tmp:
        old_env, old_cwd = os.environ.get("WETSHEAR_RUNS"), os.getcwd()
        os.environ["WETSHEAR_RUNS"] = str(Path(tmp) / "runs")
        os.chdir(tmp)
        try:
            for argv in cases(limit):
                results[tuple(argv)] = run_case(argv, seconds)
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
    a = ap.parse_args()
    res = probe(a.limit, a.seconds)
    kinds = {}
    for argv, (kind, detail) in res.items():
        kinds[kind] = kinds.get(kind, 0) + 1
        if kind in ("TRACEBACK", "SLOW"):
            print(kind, " ".join(repr(x) if (" " in x or not x) else x for x in argv), "->", detail)
    print(f"{len(res)} cases: " + ", ".join(f"{k} {n}" for k, n in sorted(kinds.items())))
