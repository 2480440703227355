# SPDX-License-Identifier: GPL-2.0-or-later
"""The contract of a transport law (continuum.laws): what every law declares once.

A law is one subclass of TransportLaw in a module of its own, registered in continuum.laws.LAWS
(as scipy's solve_ivp registers its METHODS).  It declares

- ``Params``: a frozen dataclass, one field per parameter, each made with :func:`param` (its
  unit, its valid range, a one-line description).  The first field is always ``C_liq``, the
  liquid transport coefficient C* (non-dimensional, docs/model.md §2).  Records, CLI options,
  validity checks and the report's parameter table are derived from it (``specs``);
- ``scales_with_C``: True when Q(t; C, rest) = Q_1(clock(t); rest), Q_1 the solution at C = 1,
  for fixed other parameters, so that one solve at C = 1 on the clock's times serves every C
  (workflow.analysis.continuum_setup); ``clock`` is C t unless the law's mobility changes with
  time (``time_dependent``: C(t) = C h(t), clock = C int_0^t h; the solvers then integrate the
  C = 1 operator on the clock);
- ``matrix_2d`` / ``matrix_1d``: the conservative finite-volume operator M of the full
  (x, z) and the simplified (x at one height) model, dQ_m/dt = M Q_m on the mobile liquid;
- ``split_2d``: the operator as tridiagonal sweeps for the paper scheme's dimension split,
  or None (the paper scheme then steps the unsplit M with one sparse LU);
- ``fixed_part``: liquid that never moves (None: all of it moves); Q = Q_m + fixed;
- ``positivity``: its positivity and stability condition, in words, and ``cfl`` the number
  that condition bounds for a given step.

Every M has non-negative off-diagonal entries and zero column sums: the exact solution stays
non-negative and the total liquid is conserved to round-off by every scheme built on M.
Units of the package (docs/model.md §2): lengths in d_p, time in 1/gdot_c^s.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.sparse as sp


class LawError(ValueError):
    """A law, a parameter name or a parameter value that cannot be used (one line, naming it)."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of a law, as its Params dataclass declares it."""

    name: str
    default: float
    unit: str
    lo: float
    hi: float
    doc: str
    #: the values a calibration profiles the misfit over (ascending, inside lo .. hi); () for C_liq
    scan: tuple = ()

    def check(self, value, law: str) -> float:
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise LawError(f"law {law}: parameter {self.name} = {value!r} is not a number") from None
        if not (math.isfinite(x) and self.lo <= x <= self.hi):
            raise LawError(f"law {law}: parameter {self.name} = {value!r} lies outside its range "
                           f"{self.lo:g} .. {self.hi:g} ({self.doc})")
        return x


def param(default: float, *, unit: str, lo: float, hi: float, doc: str, scan: tuple = ()):
    """A field of a law's Params dataclass with its unit, range, description and the values a
    calibration profiles it over (workflow.analysis.estimators.fitting.fit_profile)."""
    return dataclasses.field(default=default, metadata={"unit": unit, "lo": lo, "hi": hi, "doc": doc,
                                                        "scan": tuple(scan)})


#: the range of C* every law accepts (beyond it the solvers meet only round-off or a run of years)
C_RANGE = (1e-8, 1e3)


def c_param(doc: str = "liquid transport coefficient C*"):
    """The C_liq field every law's Params declares first (the paper's 3.099 as its default)."""
    return param(3.099, unit="C_liq / d_p^2 (non-dimensional)", lo=C_RANGE[0], hi=C_RANGE[1], doc=doc)


class TransportLaw:
    """Base class of the laws (see the module docstring for the contract)."""

    name: ClassVar[str]
    summary: ClassVar[str]
    #: the docs/model.md section that argues the law's physics
    section: ClassVar[str]
    Params: ClassVar[type]
    scales_with_C: ClassVar[bool] = True
    #: names of the extra data ``matrix_2d`` needs (``data`` argument), e.g. ("n_rows",)
    needs: ClassVar[tuple[str, ...]] = ()
    #: the mobility changes with time as C h(t), the same everywhere (see ``clock``)
    time_dependent: ClassVar[bool] = False
    #: its data are measured over the whole run (a forecast from the first T s would see the future)
    data_over_run: ClassVar[bool] = False

    def clock(self, p, t, data: dict | None = None):
        """The time of the C = 1 solution that the law reaches at time t: C int_0^t h(t') dt'
        (C t for a law whose mobility does not change with time; ``data``: the law's measured data)."""
        return p.C_liq * t

    # -- parameters --------------------------------------------------------------------
    @classmethod
    def specs(cls) -> list[ParamSpec]:
        out = []
        for f in dataclasses.fields(cls.Params):
            m = f.metadata
            out.append(ParamSpec(f.name, f.default, m["unit"], m["lo"], m["hi"], m["doc"], m.get("scan", ())))
        return out

    @classmethod
    def shape_names(cls) -> list[str]:
        """The parameters besides C_liq."""
        return [s.name for s in cls.specs() if s.name != "C_liq"]

    @classmethod
    def params(cls, **values):
        """Params from keyword values (defaults for the others), each checked against its range."""
        specs = {s.name: s for s in cls.specs()}
        bad = [k for k in values if k not in specs]
        if bad:
            raise LawError(f"law {cls.name}: unknown parameter {', '.join(bad)} (its parameters: "
                           f"{', '.join(specs)})")
        return cls.Params(**{k: specs[k].check(v, cls.name) for k, v in values.items()})

    @classmethod
    def with_C(cls, p, C: float):
        """``p`` with C_liq replaced (not range-checked: the unit solve uses C = 1)."""
        return dataclasses.replace(p, C_liq=float(C))

    @classmethod
    def shape(cls, p) -> dict:
        """{name: value} of the parameters besides C_liq."""
        return {n: getattr(p, n) for n in cls.shape_names()}

    # -- operators ---------------------------------------------------------------------
    def matrix_2d(self, p, gdot: np.ndarray, dz: float, dx: float, data: dict | None = None) -> sp.csr_matrix:
        raise NotImplementedError

    def matrix_1d(self, p, gdot: np.ndarray, dx: float, data: dict | None = None) -> sp.csr_matrix:
        raise NotImplementedError

    def split_2d(self, p, gdot: np.ndarray, dz: float, dx: float, data: dict | None = None):
        """Tridiagonal sweeps for the paper scheme's dimension split, or None (unsplit)."""
        return None

    def fixed_part(self, p, Q_init: np.ndarray) -> np.ndarray | None:
        """Liquid that never moves (same shape as Q_init), or None."""
        return None

    # -- positivity and stability ---------------------------------------------------------
    positivity: ClassVar[str] = ("M has non-negative off-diagonals and zero column sums: the exact solution "
                                 "stays >= 0 and conserves the liquid; the theta scheme (weight f) is positive "
                                 "while (1-f) dt max|M_PP| <= 1 (sub-stepped or refused beyond), TR-BDF2 "
                                 "is L-stable at any step")

    def cfl(self, p, gdot_max: float, dt: float, h: float) -> float:
        """The paper's CFL number C gdot_max dt / h^2 (docs/model.md §2) for this law's mobility."""
        from continuum.profiles import cfl_number

        return cfl_number(p.C_liq, gdot_max, dt, h)

    def data_check(self, data: dict | None) -> dict:
        data = dict(data or {})
        missing = [k for k in self.needs if k not in data]
        if missing:
            raise LawError(f"law {self.name}: needs {', '.join(missing)} (measured from the DEM run)")
        return data
