# SPDX-License-Identifier: GPL-2.0-or-later
"""The wheel built from pyproject.toml holds every module of the tree (setuptools' package
discovery), each imports from the installed copy, and a command that needs the checkout's
scenes says so in one line."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("continuum", "coarse_grain", "workflow")

IMPORT_ALL = """
import importlib, pkgutil, sys
site = sys.argv[1]
names = []
for top in {packages!r}:
    mod = importlib.import_module(top)
    assert mod.__file__.startswith(site), (top, mod.__file__)
    names.append(top)
    for info in pkgutil.walk_packages(mod.__path__, top + "."):
        if info.name.endswith(".__main__"):      # runs the command line when imported
            continue
        m = importlib.import_module(info.name)
        assert m.__file__.startswith(site), (info.name, m.__file__)
        names.append(info.name)
print("\\n".join(sorted(names)))
"""


def _tree_modules() -> set[str]:
    out = set()
    for top in PACKAGES:
        for p in (ROOT / top).rglob("*.py"):
            rel = p.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            if (ROOT.joinpath(*parts[:-1]) / "__init__.py").exists() or len(parts) == 1:
                out.add(".".join(parts))
    return out - {"workflow.cli.__main__"}


def test_wheel_holds_and_imports_every_module(tmp_path):
    run = dict(capture_output=True, text=True, timeout=300)
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(tmp_path / "dist")], cwd=tmp_path, **run)
    assert r.returncode == 0, r.stderr[-2000:]
    wheel = next((tmp_path / "dist").glob("wetshear-*.whl"))
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
                       cwd=tmp_path, **run)
    assert r.returncode == 0, r.stderr[-2000:]
    env = {**os.environ, "PYTHONPATH": str(site)}
    r = subprocess.run([sys.executable, "-c", IMPORT_ALL.format(packages=PACKAGES), str(site)], cwd=tmp_path,
                       env=env, **run)
    assert r.returncode == 0, r.stderr[-3000:]
    assert set(r.stdout.split()) >= _tree_modules(), _tree_modules() - set(r.stdout.split())
    assert (site / "wetshear-0.1.0.dist-info" / "licenses" / "LICENSE").is_file()
    r = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", "demo", "--check"], cwd=tmp_path,
                       env=env, **run)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and "not with an installed wheel" in err[0], r.stderr
