# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear analytic` on bad input: exit 2, one line naming the option and (for a physically
meaningless value) the valid range, no traceback, no output; a grid beyond the available memory
is refused before it is allocated (workflow/memory.py)."""
from __future__ import annotations

import pytest

from bad_input import refused

ANALYTIC = [  # id, arguments after `analytic`, words
    ("W-degenerate", ["drift", "--W", "1e-300"], ["--W = 1e-300 is outside the valid range [0.1, 100]"]),
    ("W-zero", ["drift", "--W", "0"], ["--W = 0 is outside"]),
    ("W-negative", ["diffusion", "--W", "-3"], ["--W = -3 is outside"]),
    ("W-nan", ["drift", "--W", "nan"], ["--W must be finite, got nan"]),
    ("W-missing", ["drift"], ["the following arguments are required: --W"]),
    ("kind", ["advection", "--W", "3"], ["unknown analytic solution 'advection'"]),
    ("nx-one", ["drift", "--W", "3", "--nx", "1"], ["--nx must be >= 2"]),
    ("nx-beyond-memory", ["drift", "--W", "3", "--nx", "100000000000"], ["--nx 100000000000 needs"]),
    ("times-decreasing", ["drift", "--W", "3", "--times", "3,2"], ["--times must be strictly increasing"]),
    ("t-end-inf", ["drift", "--W", "3", "--t-end", "inf"], ["--t-end must be finite, got inf"]),
    ("C-liq-zero", ["drift", "--W", "3", "--C-liq", "0"], ["--C-liq must be positive"]),
    ("V-negative", ["diffusion", "--W", "3", "--V", "-1"], ["--V must be positive"]),
    ("Lx-zero", ["drift", "--W", "3", "--Lx", "0"], ["--Lx must be positive"]),
    ("convention", ["drift", "--W", "3", "--convention", "other"], ["invalid choice: 'other'"]),
]


@pytest.mark.parametrize("case", ANALYTIC, ids=[c[0] for c in ANALYTIC])
def test_analytic_refuses(tmp_path, capsys, case):
    _, args, words = case
    refused(capsys, ["analytic", *args], words, tmp_path)
