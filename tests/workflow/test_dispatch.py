# SPDX-License-Identifier: GPL-2.0-or-later
"""The `wetshear` dispatcher: user errors are one line and exit 2, a bug is not hidden as one,
every command module exists, and the pipeline's stages, commands, make targets and the stage
table of docs/workflow.md map one to one."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from workflow.cli import main as cli_main_fn
from workflow.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
main_mod = sys.modules["workflow.cli.main"]


def test_user_error_is_one_line_and_exit_2(monkeypatch, capsys):
    import workflow.cli.report as report

    def bad(args):
        raise UserError("runs/x/calibrate/calibration.json: field 'C_liq' missing")

    monkeypatch.setattr(report, "run", bad)
    assert cli_main_fn(["report", "x"]) == 2
    err = capsys.readouterr().err
    assert err == "wetshear report: error: runs/x/calibrate/calibration.json: field 'C_liq' missing\n"


@pytest.mark.parametrize("exc", [KeyError("C_liq"), ValueError("shapes do not match"), FileNotFoundError("x")])
def test_a_bug_is_not_turned_into_a_user_error(monkeypatch, capsys, exc):
    import workflow.cli.report as report

    def buggy(args):
        raise exc

    monkeypatch.setattr(report, "run", buggy)
    with pytest.raises(type(exc)):
        cli_main_fn(["report", "x"])
    assert "error" not in capsys.readouterr().err


def test_a_bug_exits_1_with_its_traceback():
    code = ("import sys, workflow.cli.study as s; s.run = lambda a: {}['tiers']; "
            "from workflow.cli import main; sys.exit(main(['study', 'x']))")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 1
    assert "Traceback" in p.stderr and "KeyError: 'tiers'" in p.stderr and "wetshear study: error" not in p.stderr


def test_argparse_errors_are_one_line_and_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        cli_main_fn(["calibrate", "x", "--convention", "gauss"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wetshear calibrate: error: argument --convention: invalid choice")


def test_a_missing_command_module_is_an_error(monkeypatch):
    monkeypatch.setitem(main_mod.COMMANDS, "nothing", ("workflow.cli.no_such_module", "not there"))
    with pytest.raises(ModuleNotFoundError):
        main_mod.build_parser()


def test_stages_commands_make_targets_and_docs_map_one_to_one():
    from workflow.report.timings import STAGES

    assert set(STAGES) <= set(main_mod.COMMANDS)
    mk = (ROOT / "workflow" / "pipeline.mk").read_text()
    # each stage's recipe runs the command of its name: $(call timed,STAGE,$(WETSHEAR) STAGE ...)
    timed = dict(re.findall(r"\$\(call timed,(\w+),\$\(WETSHEAR\) (\w+)", mk))
    assert {s: timed.get(s) for s in STAGES} == {s: s for s in STAGES}
    # and has a make target of its name
    for s in STAGES:
        assert re.search(rf"^{s}:\s+validate-check ", mk, re.M), s
    # the stage table of docs/workflow.md: one row per stage, in order, with `wetshear STAGE`
    rows = re.findall(r"^\| (\w+) \| `wetshear (\w+)", (ROOT / "docs" / "workflow.md").read_text(), re.M)
    assert rows == [(s, s) for s in STAGES]
