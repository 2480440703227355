# SPDX-License-Identifier: GPL-2.0-or-later
"""docs/architecture.md names every module of the Python packages in its package's row, so the
map cannot drift from the tree (a module added or moved fails here until the map says where)."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ["continuum", "coarse_grain", "workflow", "workflow/dem", "workflow/analysis",
            "workflow/analysis/estimators", "workflow/report", "workflow/reference", "workflow/cli", "workflow/sweep", "workflow/records"]


def rows() -> dict[str, str]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    return {m.group(1): m.group(2) for m in re.finditer(r"^\| `([\w/]+)/` \| (.*) \|$", text, re.M)}


@pytest.mark.parametrize("package", PACKAGES)
def test_every_module_is_in_the_map(package):
    row = rows().get(package)
    assert row is not None, f"docs/architecture.md: no row for `{package}/`"
    named = set(re.findall(r"`(\w+)\.py`", row))
    have = {p.stem for p in (ROOT / package).glob("*.py") if p.stem != "__init__"}
    assert have - named == set(), f"`{package}/` modules missing from docs/architecture.md: {sorted(have - named)}"
    assert named - have == set(), f"docs/architecture.md names modules `{package}/` does not have: {sorted(named - have)}"


def test_no_package_without_a_row():
    pkgs = {str(p.parent.relative_to(ROOT)) for top in ("continuum", "coarse_grain", "workflow")
            for p in (ROOT / top).rglob("__init__.py")}
    assert pkgs <= set(rows()), sorted(pkgs - set(rows()))
