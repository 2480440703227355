# SPDX-License-Identifier: GPL-2.0-or-later
"""``--law NAME --param KEY=VALUE``: a transport law (continuum.laws) on the command line.

The options are derived from the registry: the help lists every law with its parameters,
units and ranges from its Params declaration, and the values are checked against them
(UserError, exit 2, naming the law and the parameter)."""
from __future__ import annotations

from continuum import laws
from workflow.errors import UserError


def law_help() -> str:
    parts = []
    for name, cls in laws.LAWS.items():
        ps = [f"{s.name} [{s.unit}] {s.lo:g}..{s.hi:g}" for s in cls.specs() if s.name != "C_liq"]
        parts.append(f"{name}" + (f" ({'; '.join(ps)})" if ps else ""))
    return "; ".join(parts)


def add_law_arguments(p, default: str | None = laws.DEFAULT) -> None:
    p.add_argument("--law", default=default, metavar="NAME",
                   help=f"transport law (continuum.laws, docs/model.md §7; default {default}): {law_help()}")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="a parameter of the law besides C_liq (repeat for more; the others take their defaults)")


def law_from_args(a) -> tuple[str, dict]:
    """(law name, {parameter: value}) of --law / --param, checked (UserError otherwise)."""
    name = a.law if a.law is not None else laws.DEFAULT
    try:
        law = laws.get(name)
        params = laws.parse_params(law, a.param)
    except laws.LawError as exc:
        raise UserError(str(exc)) from None
    if "C_liq" in params:
        raise UserError("--param C_liq: C_liq is calibrated (or given with --C-liq), not a law parameter")
    return name, params
