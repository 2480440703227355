# SPDX-License-Identifier: GPL-2.0-or-later
"""The hostile-input probe (tests/workflow/hostile_probe.py: every option of every command with
16 hostile values, read from the parser) ends every case in a one-line refusal or a run, never in
a traceback or in long work started by a hostile value (issue 19, classes 5 and 6).

Given a run that does not exist, a command may refuse the run before it reads an option; so the
commands that take a run are probed a second time on a staged, finished tiny run (issue 29,
item 14), where each option is parsed and checked as it is used: there a refusal must also name
the option it refuses."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hostile_probe
from workflow import layout

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "workflow.cli"]


def test_no_case_of_the_probe_escapes():
    res = hostile_probe.probe(seconds=8)
    assert len(res) >= 300
    bad = {" ".join(k): v for k, v in res.items() if v[0] in ("TRACEBACK", "SLOW")}
    assert not bad, bad
    kinds = [v[0] for v in res.values()]
    assert kinds.count("refused") > 0.9 * len(res)        # hostile values are refused, not taken


@pytest.fixture(scope="module")
def staged_tiny(tiny_run, tmp_path_factory):
    """A copy of the session's tiny run taken through cg, fit, calibrate, continuum, study (quick) and
    report (what the commands that take a run read), made once; the probe copies it again per command."""
    root = tmp_path_factory.mktemp("staged")
    shutil.copytree(layout.dem_dir(tiny_run), root / "tiny" / "dem")
    env = {**os.environ, "WETSHEAR_RUNS": str(root)}
    for argv in (["cg", "tiny", "--no-progress"], ["fit", "tiny"], ["calibrate", "tiny", "--bootstrap", "20"],
                 ["continuum", "tiny"], ["study", "tiny", "--quick"], ["report", "tiny"]):
        p = subprocess.run(CLI + argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, (argv, p.stdout[-2000:], p.stderr[-2000:])
    return root / "tiny"


#: (command, option) -> what still has to change there: the findings of the staged probe in files
#: this test's owner does not own (issue 29, item 14; listed in its report).  A finding of any
#: other option fails the test; an entry fixed elsewhere stops being a finding and should go.
PENDING = {
    ("forecast", "--calibrate-on"): "the refusal of a run that is not one names the value, not "
                                    "--calibrate-on (workflow/cli/forecast.py: open_run's UserError)",
    ("forecast", "--closure"): "nargs='?': a value such as -inf is read as an unknown option by argparse",
    ("forecast-trade", "--cheap"): "the refusal names the run given, not --cheap (workflow/cli/forecast_trade.py)",
    ("forecast-trade", "--bootstrap"): "1e21 samples: ValueError traceback (workflow.memory.require_bootstrap "
                                       "before the trade)",
    ("study", "--dem-runs"): "the refusal names the run given, not --dem-runs (workflow/cli/study.py)",
    ("study", "--dem-settings"): "the refusal names the file given, not --dem-settings (workflow/cli/study.py)",
    ("dem-settings", "--from"): "the refusal names the file given, not --from (workflow/cli/dem_settings.py)",
    ("dem-settings", "--baseline"): "a progress line on stderr before the refusal: two lines "
                                    "(workflow/cli/dem_settings.py)",
    ("export", "--limit-mb"): "1e308: OverflowError traceback; the size refusal says 'the limit', not --limit-mb "
                              "(workflow/cli/export.py)",
    ("laws", "--calibrate-until"): "1e308 is not refused before the laws' calibrations start (workflow/cli/laws.py)",
    ("laws", "--bootstrap"): "a valid value starts every law's calibration, longer than the probe's 8 s on tiny",
}


@pytest.mark.dem
@pytest.mark.slow
def test_a_staged_run_checks_every_option_and_names_it(staged_tiny):
    res = hostile_probe.probe(seconds=8, staged=staged_tiny)
    assert len(res) >= 1000
    assert {k[0] for k in res} == {c for c in hostile_probe.RUN_COMMANDS if c not in ("variants", "report")}
    findings = {}
    for case, (kind, detail) in res.items():
        if kind in ("TRACEBACK", "SLOW") or (kind == "refused" and not hostile_probe.names_option(list(case), detail)):
            findings.setdefault((case[0], case[-2]), []).append(f"{case[-1]!r}: {kind} {detail[:200]}")
    new = {k: v[:3] for k, v in findings.items() if k not in PENDING}
    assert not new, new
    # the options the unstaged probe never reached are parsed, and the refusal names them
    for case, word in ((("calibrate", "tiny", "--t-range", "3,2,1"), "--t-range"),
                       (("calibrate", "tiny", "--calibrate-until", "1e308"), "--calibrate-until"),
                       (("fit", "tiny", "--t-min", "1e308"), "t-min"),
                       (("forecast", "tiny", "--calibrate-until", "3", "--until", "1e308"), "--until")):
        kind, detail = res[case]
        assert kind == "refused" and word in detail, (case, kind, detail)
    kinds = [v[0] for v in res.values()]
    assert kinds.count("refused") > 0.75 * len(res)        # most hostile values are refused
