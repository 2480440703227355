# SPDX-License-Identifier: GPL-2.0-or-later
"""The records' height keys come from workflow.records.heights alone: the shipped files use its
three spellings, and no other module spells a height key by hand."""
import json
import re
from pathlib import Path

from workflow.records.heights import paper_key, row_key, score_key

ROOT = Path(__file__).resolve().parents[2]


def test_the_three_spellings():
    assert (row_key(3.583), paper_key(3.6), score_key(3.6)) == ("z=3.58", "z=3.6", "z3.6")
    assert (row_key(5.4), paper_key(5.4), score_key(5.43)) == ("z=5.40", "z=5.4", "z5.4")


def test_the_shipped_records_use_them():
    m = json.loads((ROOT / "validation/paper72/metrics.json").read_text())
    assert sorted(m["x_c_rel_error"]) == sorted(row_key(z) for z in m["heights"])
    assert sorted(m["paper_comparison"]["per_height"]) == sorted(paper_key(z) for z in (3.6, 5.4))
    run = json.loads((ROOT / "validation/dem_settings/dem_settings.json").read_text())["runs"][0]
    assert {"drain_late_" + score_key(3.6), "drain_late_" + score_key(5.4)} <= set(run)


def test_no_module_spells_a_height_key_by_hand():
    hand = re.compile(r"""f["']z=?\{|f["']W_z\{|["']z=["']\s*\+""")
    found = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "workflow").rglob("*.py"))
             if p.name != "heights.py" and hand.search(p.read_text())]
    assert found == []
