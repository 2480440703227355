# SPDX-License-Identifier: GPL-2.0-or-later
"""Transport laws of the liquid, by name (as scipy.integrate.solve_ivp's METHODS).

``LAWS[name]`` is a continuum.laws.base.TransportLaw subclass; ``get(name)`` an instance.  Every
solver, calibration, forecast and report takes a law by name and reads its Params declaration
(continuum.laws.base for the contract).  To add a law: one module here with its Params
dataclass and operators, one line in LAWS, its tests (tests/continuum/test_laws.py runs the
contract on every law) and its section in docs/model.md §7.
"""
from __future__ import annotations

from continuum.laws.aging import AgingLaw
from continuum.laws.base import LawError, ParamSpec, TransportLaw
from continuum.laws.depth import DepthLaw
from continuum.laws.grain import GrainLaw
from continuum.laws.gravity import GravityLaw
from continuum.laws.immobile import ImmobileLaw
from continuum.laws.paper import PaperLaw
from continuum.laws.rupture import RuptureLaw

#: every law, the default first
LAWS: dict[str, type[TransportLaw]] = {c.name: c for c in (PaperLaw, ImmobileLaw, GrainLaw, AgingLaw, RuptureLaw, DepthLaw, GravityLaw)}
DEFAULT = "paper"


def get(name: str) -> TransportLaw:
    """The law registered as ``name`` (LawError listing the known laws otherwise)."""
    try:
        return LAWS[name]()
    except (KeyError, TypeError):
        raise LawError(f"unknown law {name!r} (known: {', '.join(LAWS)})") from None


def parse_params(law: TransportLaw, items) -> dict:
    """['r_grain=2', ...] -> {'r_grain': 2.0} checked against ``law``'s Params (LawError)."""
    out = {}
    for item in items or ():
        key, sep, value = str(item).partition("=")
        if not sep or not key.strip():
            raise LawError(f"--param {item!r}: expected NAME=VALUE (law {law.name}: {', '.join(law.shape_names()) or 'no parameter besides C_liq'})")
        key = key.strip()
        if key in out:
            raise LawError(f"--param {key}: given twice")
        specs = {s.name: s for s in law.specs()}
        if key not in specs:
            raise LawError(f"--param {key}: law {law.name} has no parameter {key} (its parameters: "
                           f"{', '.join(specs)})")
        out[key] = specs[key].check(value.strip(), law.name)
    return out


__all__ = ["LAWS", "DEFAULT", "get", "parse_params", "LawError", "ParamSpec", "TransportLaw"]
