# SPDX-License-Identifier: GPL-2.0-or-later
"""Citations of the model document (issue 18): the project cites docs/model.md, never the old
upper-case design-notes name, and every citation names something that page has.

Sections are cited as "docs/model.md §N" (a "## N." or "### N.M" heading of docs/model.md) and
equations as "docs/model.md eq. (N.M)" (a label "(N.M)" that opens a line of docs/model.md);
lists are written "§3.1, §3.2", "§3.1-§3.3", "eqs. (4.1), (4.2)".  The sign § is reserved for
these section numbers, so every "§N" of the project must be a heading of docs/model.md.

Scanned: the project's *.py, *.h, *.cpp, *.md, *.liggghts, *.toml, *.mk and Makefile files, not
.venv/, .git/, runs/, build folders, LIGGGHTS' own sources (liggghts-src/) and the data files of
validation/ (its *.md are scanned).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MODEL_DOC = ROOT / "docs" / "model.md"

SUFFIXES = {".py", ".h", ".cpp", ".md", ".liggghts", ".toml", ".mk"}
NAMES = {"Makefile"}
SKIP_ANYWHERE = {".venv", ".git", "build", "liggghts-src", "__pycache__", ".pytest_cache", ".stamps", "node_modules"}
SKIP_AT_ROOT = {"runs"}

OLD_NAME = "MODEL" + ".md"                     # spelt apart so that this file does not cite it
OLD = re.compile(r"\b" + re.escape(OLD_NAME))
_SEP = r"(?:, and |, | and |-)"
_SEC = r"§\d+(?:\.\d+)?"
_EQ = r"\(\d+\.\d+\)"
SECTION_CITE = re.compile(rf"docs/model\.md ({_SEC}(?:{_SEP}{_SEC})*)")
EQUATION_CITE = re.compile(rf"docs/model\.md eqs?\. ({_EQ}(?:{_SEP}{_EQ})*)")
SECTION_TOKEN = re.compile(r"§(\d+(?:\.\d+)?)")
EQUATION_TOKEN = re.compile(r"\((\d+\.\d+)\)")
HEADING = re.compile(r"^#{2,6} (\d+(?:\.\d+)?)\.? ", re.M)
LABEL = re.compile(r"^\s*(?:- )?\((\d+\.\d+)\) ", re.M)


def project_files() -> list[Path]:
    out = []
    for dirpath, dirnames, filenames in os.walk(ROOT):
        here = Path(dirpath)
        at_root = here == ROOT
        dirnames[:] = [d for d in dirnames if d not in SKIP_ANYWHERE and not d.endswith(".egg-info")
                       and not (at_root and d in SKIP_AT_ROOT)]
        in_validation = here.relative_to(ROOT).parts[:1] == ("validation",)
        for name in filenames:
            p = here / name
            if name in NAMES or p.suffix in SUFFIXES:
                if in_validation and p.suffix != ".md":
                    continue
                out.append(p)
    return sorted(out)


def model_targets(text: str) -> tuple[set[str], set[str]]:
    """(section numbers of the headings, equation labels) of the model document's text."""
    return set(HEADING.findall(text)), set(LABEL.findall(text))


def citation_problems(text: str, sections: set[str], equations: set[str]) -> list[str]:
    """What is wrong with the citations of one file's text (empty: nothing)."""
    bad = [f"line {text.count(chr(10), 0, m.start()) + 1}: cites {OLD_NAME}" for m in OLD.finditer(text)]
    for m in SECTION_TOKEN.finditer(text):
        if m.group(1) not in sections:
            bad.append(f"line {text.count(chr(10), 0, m.start()) + 1}: §{m.group(1)} is no heading of docs/model.md")
    for m in EQUATION_CITE.finditer(text):
        for label in EQUATION_TOKEN.findall(m.group(1)):
            if label not in equations:
                bad.append(f"line {text.count(chr(10), 0, m.start()) + 1}: eq. ({label}) is no label of docs/model.md")
    return bad


TARGETS = model_targets(MODEL_DOC.read_text(encoding="utf-8"))
FILES = project_files()
TEXTS = {p: p.read_text(encoding="utf-8", errors="replace") for p in FILES}


def test_the_model_document_has_the_numbers_the_project_cites():
    sections, equations = TARGETS
    assert {"1", "2", "3", "3.1", "3.2", "3.3", "3.4", "4", "5", "6"} <= sections
    assert {"2.1", "2.2", "3.1", "4.1", "4.2", "5.1", "6.1", "6.2", "6.3", "6.4"} <= equations
    assert len(FILES) > 100 and ROOT / "liggghts_plugin" / "bridge_law.h" in TEXTS
    assert not any(p.relative_to(ROOT).parts[0] in {"runs", ".venv"} for p in FILES)


def test_no_file_cites_the_old_name_and_every_citation_exists():
    sections, equations = TARGETS
    bad = [f"{p.relative_to(ROOT)}: {b}" for p, t in TEXTS.items() for b in citation_problems(t, sections, equations)]
    assert not bad, "\n".join(bad)
    n_sec = sum(len(SECTION_CITE.findall(t)) for t in TEXTS.values())
    n_eq = sum(len(EQUATION_CITE.findall(t)) for t in TEXTS.values())
    assert n_sec > 50 and n_eq > 10, (n_sec, n_eq)      # the patterns still find the project's citations


def test_the_check_catches_wrong_citations():
    sections, equations = TARGETS
    ok = "docs/model.md §3.2, docs/model.md §3.1-§3.3 and docs/model.md eqs. (4.1), (4.2) and eq. (2.1)"
    assert citation_problems(ok, sections, equations) == []
    s = "\u00a7"                                        # written escaped: this file is scanned too
    assert len(citation_problems(f"see {OLD_NAME} 3.2", sections, equations)) == 1
    assert len(citation_problems(f"docs/model.md {s}9 and {s}3.9", sections, equations)) == 2
    assert len(citation_problems("docs/model.md eqs. (2.1), (3" + ".2)", sections, equations)) == 1
    assert "(3.2)" not in {f"({e})" for e in equations} and "3.2" in sections   # the collision of the issue
