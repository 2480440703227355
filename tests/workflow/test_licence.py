# SPDX-License-Identifier: GPL-2.0-or-later
"""The project's licence: LICENSE at the root is the GPL version 2 (the project is
GPL-2.0-or-later, as LIGGGHTS), and every source file says so in an SPDX line near its top."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = ("liggghts_plugin", "dem_inputs", "continuum", "coarse_grain", "workflow", "tests", "benchmarks", ".ci")
SUFFIXES = {".py", ".cpp", ".h", ".mk", ".sh"}
SKIP_DIRS = {"build", "__pycache__", "decks"}


def sources():
    yield ROOT / "Makefile"
    for top in SOURCES:
        for p in sorted((ROOT / top).rglob("*")):
            if p.is_file() and not SKIP_DIRS & set(p.relative_to(ROOT).parts) and \
                    (p.suffix in SUFFIXES or p.name in ("Makefile", "run")):
                yield p


def test_licence_is_gpl_2():
    text = (ROOT / "LICENSE").read_text()
    assert "GNU GENERAL PUBLIC LICENSE" in text and "Version 2, June 1991" in text


def test_every_source_file_has_its_spdx_line():
    files = list(sources())
    assert len(files) > 100
    missing = [str(p.relative_to(ROOT)) for p in files
               if "SPDX-License-Identifier: GPL-2.0-or-later" not in "".join(p.read_text().splitlines(True)[:3])]
    assert missing == []
