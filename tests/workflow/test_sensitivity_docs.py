# SPDX-License-Identifier: GPL-2.0-or-later
"""docs/sensitivity.md quotes the shipped sweep (validation/sensitivity/sweep.json): its tables
are that file rendered by workflow.report.sweep_tables (regenerate with `python -m
workflow.report.sweep_tables FILE points|elasticities|cost`), the numbers its prose quotes are
checked against the file below, and the shipped files match their manifest (SHA-256)."""
import json
import re
from pathlib import Path

import pytest

from workflow.reference.verify import verify
from workflow.report.sweep_tables import TABLES

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "validation" / "sensitivity"
BLOCK = re.compile(r"<!-- sweep-table (\S+) (\w+) -->\n(.*?)\n<!-- /sweep-table -->", re.S)


def blocks():
    return BLOCK.findall((ROOT / "docs" / "sensitivity.md").read_text())


def test_the_page_quotes_every_table_of_the_shipped_sweep():
    assert {(src, kind) for src, kind, _ in blocks()} == {
        ("validation/sensitivity/sweep.json", k) for k in TABLES}


@pytest.mark.parametrize("src,kind,body", blocks(), ids=[f"{s}:{k}" for s, k, _ in blocks()])
def test_docs_table_is_the_shipped_data(src, kind, body):
    expected = TABLES[kind](json.loads((ROOT / src).read_text()))
    assert body.strip() == expected.strip(), f"regenerate: python -m workflow.report.sweep_tables {src} {kind}"


def test_the_shipped_sweep_matches_its_manifest():
    man = verify(SHIPPED)
    assert {f["name"] for f in man["files"]} >= {"sweep.json", "sweep.png"}
    assert sum(f["bytes"] for f in man["files"]) < 5e6


NUMBER = re.compile(r"<!-- n (\S+) -->([^<]+)<!-- /n -->")


def _lookup(doc: dict, path: str):
    """'NAME:KEY' (a point's mean), 'NAME:KEY:spread', or 'paper_regime:...' (keys and list
    indices into that block)."""
    if path.split(":")[0] in ("paper_regime", "elasticities"):
        v = doc[path.split(":")[0]]
        for k in path.split(":")[1:]:
            v = v[int(k)] if isinstance(v, list) else v[k]
        return v
    name, key, *what = path.split(":")
    p = next(p for p in doc["points"] if p["name"] == name)
    return p["spread" if what == ["spread"] else "scores"][key]


def test_the_numbers_in_the_prose_are_the_shipped_ones():
    """Every number the page marks <!-- n NAME:KEY -->x<!-- /n --> is the file's, to its digits."""
    doc = json.loads((SHIPPED / "sweep.json").read_text())
    text = (ROOT / "docs" / "sensitivity.md").read_text()
    marks = NUMBER.findall(text)
    assert marks, "the page marks its numbers"
    for path, shown in marks:
        value = _lookup(doc, path)
        mantissa = shown.strip().lstrip("+-").split("e")[0].lstrip("0.")
        digits = len(re.sub(r"[^0-9]", "", mantissa)) or 1
        assert float(shown) == pytest.approx(value, rel=0.6 * 10 ** (1 - digits)), (path, shown, value)
