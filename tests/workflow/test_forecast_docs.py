# SPDX-License-Identifier: GPL-2.0-or-later
"""The forecast tables that README.md and docs/workflow.md quote are the shipped forecast.json
files, rendered by workflow.report.forecast_section.markdown_table (a changed result cannot
leave a stale table: regenerate with `python -m workflow.report.forecast_section FILE`)."""
import json
import re
from pathlib import Path

import pytest

from workflow.report.forecast_section import markdown_table

ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(r"<!-- forecast-table (\S+) -->\n(.*?)\n<!-- /forecast-table -->", re.S)


def blocks():
    out = []
    for doc in ("README.md", "docs/workflow.md"):
        for src, body in BLOCK.findall((ROOT / doc).read_text()):
            out.append((doc, src, body))
    return out


def test_the_docs_quote_the_shipped_trades():
    srcs = {src for _, src, _ in blocks()}
    assert {"validation/paper72/forecast.json", "validation/demo_forecast/forecast.json"} <= srcs


@pytest.mark.parametrize("doc,src,body", blocks(), ids=[f"{d}:{s}" for d, s, _ in blocks()])
def test_docs_table_is_the_shipped_data(doc, src, body):
    expected = markdown_table(json.loads((ROOT / src).read_text()))
    assert body.strip() == expected.strip(), f"{doc}: regenerate with python -m workflow.report.forecast_section {src}"
