# SPDX-License-Identifier: GPL-2.0-or-later
"""The continuum problem is written once (workflow.analysis.cell_problem): the calibration's
record, its set-up, the study's problem and the standalone solver's defaults all derive from it."""
from dataclasses import fields

from workflow.analysis.cell_problem import CellProblem
from workflow.analysis.continuum_setup import ContinuumSetup
from workflow.analysis.study import Problem
from workflow.records import SetupRecord

GRID = {"nx", "nz", "initial", "profile"}


def test_the_record_holds_the_problem_and_its_grid_only():
    rec = {f.name for f in fields(SetupRecord)} - {"absent", "path"}
    assert rec == set(CellProblem.problem_fields()) | GRID


def test_set_up_and_study_problem_are_the_cell_problem():
    for cls in (ContinuumSetup, Problem):
        assert issubclass(cls, CellProblem)
        assert set(CellProblem.problem_fields()) <= {f.name for f in fields(cls)}


def test_the_standalone_defaults_are_the_papers_problem():
    from workflow.cli.continuum import STANDALONE

    p = CellProblem.paper()
    for k in ("Q0", "V", "W_top", "H", "alpha", "W_min", "Lx", "convention", "law"):
        assert STANDALONE[k] == getattr(p, k), k


def test_solve_keywords_are_the_solvers():
    import inspect

    from continuum.solvers import solve_full

    assert set(CellProblem.paper().solve_kwargs()) <= set(inspect.signature(solve_full).parameters)
