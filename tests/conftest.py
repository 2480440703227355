# SPDX-License-Identifier: GPL-2.0-or-later
"""Shared pytest fixtures.

DEM fixtures run the real LIGGGHTS with the real liquid/migration plugin; they never mock it.
The `tiny` scene is run once per test session (1 rank) and shared by every test that needs
a real run (DEM checks, coarse graining of a real dump, the workflow end to end).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
WETSHEAR = [sys.executable, "-m", "workflow.cli"]


def pytest_configure(config):
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    os.environ.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")


@pytest.fixture(scope="session")
def liggghts():
    """Path of the stock liggghts executable (Debian 3.8); the suite requires it."""
    exe = shutil.which("liggghts")
    assert exe, "liggghts is not installed: run `make setup`"
    return exe


@pytest.fixture(scope="session")
def plugin_lib():
    """The built liquid/migration plugin (`make plugin`)."""
    from workflow.layout import plugin_library

    lib = plugin_library()
    assert lib.exists(), f"{lib} missing: run `make plugin`"
    return lib


@pytest.fixture(scope="session")
def runs_root(tmp_path_factory):
    """A private runs/ root for this test session (never the user's runs/)."""
    root = tmp_path_factory.mktemp("runs")
    os.environ["WETSHEAR_RUNS"] = str(root)
    return root


@pytest.fixture(scope="session")
def tiny_run(runs_root, liggghts, plugin_lib):
    """Run dir of a complete `tiny` scene DEM run (1 rank), made once per session."""
    cmd = WETSHEAR + ["dem", "run", "tiny", "--np", "1"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "WETSHEAR_RUNS": str(runs_root)})
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return runs_root / "tiny"
