# SPDX-License-Identifier: GPL-2.0-or-later
"""The continuum problem of a split-bottom cell, written once (docs/model.md §2, §7).

CellProblem holds what defines the problem the continuum solves - the half cell, the shear band
W(z) of (2.1) and its gdot convention (2.2), the initial liquid and the transport law with its
parameters besides C_liq - in non-dimensional units (lengths in d_p, velocities in d_p gdot_c^s).
Every user derives from it instead of restating it:

- the calibration's set-up (continuum_setup.ContinuumSetup: + the grid, gdot and Q_init arrays)
  and its record in calibration.json (records.SetupRecord: these fields and the grid's, written
  by ``ContinuumSetup.record``; tests/workflow/test_cell_problem.py keeps the two in step);
- the speed-accuracy study's problem (study.Problem: + C and the DEM's profiles), whose tiers
  pass ``solve_kwargs`` to the solvers;
- the standalone solver's defaults (cli/continuum.py STANDALONE: ``paper()``'s values).
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(kw_only=True)
class CellProblem:
    """Half cell x in [0, Lx], z in [0, H]; gdot from (2.2) with the band width W(z) of (2.1)."""

    Q0: float          # initial liquid content (liquid volume per volume)
    V: float           # velocity difference of the two halves
    Lx: float          # half-cell width
    H: float           # filling height (continuum domain top)
    W_top: float       # (2.1) fit: W at the surface
    H_fit: float       # (2.1) fit: height where the band would close
    alpha: float       # (2.1) fit: exponent
    W_min: float       # floor of W (docs/model.md eq. (2.1): the paper's numbers imply 1.5)
    convention: str    # (2.2) prefactor: "paper" or "erf"
    law: str = "paper"                               # transport law (continuum.laws)
    law_params: dict = field(default_factory=dict)   # its parameters besides C_liq

    #: the fields of the problem itself (not of a subclass's arrays)
    @classmethod
    def problem_fields(cls) -> tuple[str, ...]:
        from dataclasses import fields

        return tuple(f.name for f in fields(CellProblem))

    @classmethod
    def paper(cls) -> "CellProblem":
        """The paper's cell (docs/model.md §1-2): the standalone solver's defaults."""
        from continuum import profiles as pr

        return cls(Q0=pr.Q0_PAPER, V=pr.V_PAPER, Lx=pr.HALF_WIDTH, H=pr.H_FILL, W_top=pr.W_TOP, H_fit=pr.H_FILL,
                   alpha=pr.ALPHA, W_min=pr.W_MIN, convention="paper")

    def solve_kwargs(self) -> dict:
        """The problem as keywords of continuum.solvers.solve_full / solve_simplified (the law's
        data, measured from a run, is the caller's)."""
        return dict(Q0=self.Q0, Lx=self.Lx, V=self.V, W_top=self.W_top, alpha=self.alpha, W_min=self.W_min,
                    convention=self.convention, law=self.law, law_params=dict(self.law_params))
