# SPDX-License-Identifier: GPL-2.0-or-later
"""The measured numbers the README and docs/*.md quote from shipped data are that data: each is
marked ``<!-- v FILE PATH -->number<!-- /v -->`` (FILE under validation/, PATH its keys and list
indices joined by '/', optionally `` x100`` for a percentage or `` /1e6`` for millions), and must
equal the file's value rounded to the digits the text shows.  A changed result then fails here
until the sentence is updated.  (docs/sensitivity.md quotes its sweep with its own markers,
tests/workflow/test_sensitivity_docs.py.)"""
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARK = re.compile(r"<!-- v (\S+) (\S+?)(?: (x100|/1e6|/1e3))? -->([^<]*)<!-- /v -->")
SCALE = {None: 1.0, "x100": 100.0, "/1e6": 1e-6, "/1e3": 1e-3}


def marks():
    return [(page, *m.groups()) for page in PAGES for m in MARK.finditer(page.read_text())]


def value(file: str, path: str):
    """The value at PATH; a key that holds '/' itself ('liquid/migration') is matched whole."""
    v = json.loads((ROOT / "validation" / file).read_text())
    parts = path.split("/")
    while parts:
        k = parts.pop(0)
        if isinstance(v, list):
            v = v[int(k)]
            continue
        while k not in v and parts:
            k += "/" + parts.pop(0)
        v = v[k]
    return v


def shown_digits(text: str) -> tuple[float, int]:
    """The number a text shows ('5,072', '0.0396', '7e-15', '-2.2') and its significant digits."""
    t = text.replace(",", "").strip()
    mant = t.split("e")[0].lstrip("-+")
    digits = len(mant.replace(".", "").lstrip("0")) or 1
    return float(t), digits


def test_the_pages_mark_their_numbers():
    assert len(marks()) >= 20          # the README's paper72 results at least


def test_the_quoted_files_match_their_manifests():
    """Shipped data are checked against their SHA-256 before their numbers are believed."""
    from workflow.reference.verify import verify
    for folder in sorted({f.split("/")[0] for _, f, *_ in marks()}):
        man = verify(ROOT / "validation" / folder)
        names = {e["name"] for e in man["files"]}
        assert {f.split("/", 1)[1] for _, f, *_ in marks() if f.startswith(folder + "/")} <= names, folder


@pytest.mark.parametrize("page,file,path,scale,text", marks(),
                         ids=[f"{p.name}:{f}:{k}" for p, f, k, *_ in marks()])
def test_a_marked_number_is_the_shipped_one(page, file, path, scale, text):
    shown, digits = shown_digits(text)
    v = float(value(file, path)) * SCALE[scale]
    assert shown == float(f"{v:.{digits}g}"), (f"{page.name}: {text} is not validation/{file} {path} "
                                               f"({v:.{digits + 2}g}): update the sentence")
