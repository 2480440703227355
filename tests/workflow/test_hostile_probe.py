# SPDX-License-Identifier: GPL-2.0-or-later
"""The hostile-input probe (tests/workflow/hostile_probe.py: every option of every command with
16 hostile values, read from the parser) ends every case in a one-line refusal or a run, never in
a traceback or in long work started by a hostile value (issue 19, classes 5 and 6)."""
import hostile_probe


def test_no_case_of_the_probe_escapes():
    res = hostile_probe.probe(seconds=8)
    assert len(res) >= 300
    bad = {" ".join(k): v for k, v in res.items() if v[0] in ("TRACEBACK", "SLOW")}
    assert not bad, bad
    kinds = [v[0] for v in res.values()]
    assert kinds.count("refused") > 0.9 * len(res)        # hostile values are refused, not taken
