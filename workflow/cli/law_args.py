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


def add_law_arguments(p, default: str | None = laws.DEFAULT, auto: bool = False) -> None:
    p.add_argument("--law", default=default, metavar="NAME",
                   help=f"transport law (continuum.laws, docs/model.md §7; default {default}"
                        + ("; auto: the law that `wetshear laws RUN` selected, from RUN/laws/laws.json" if auto else "")
                        + f"): {law_help()}")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="a parameter of the law besides C_liq (repeat for more; the others take their defaults)")


def selected_law(run) -> tuple[str, dict]:
    """(law, the selection's record) of RUN/laws/laws.json (`wetshear laws`); UserError when the
    run has no law trial, the trial selected none, or the file is not a law trial's record (a
    link, a folder or a pipe, not JSON, a selection that names no known law): one line naming
    the file (docs/workflow.md, "Bad input")."""
    from workflow import layout
    from workflow.records import read_json

    path = layout.laws_file(run)
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise UserError(f"--law auto: {path}: not a regular file (a symbolic link, a folder or a pipe); only the "
                        "run's own law trial is read: run `wetshear laws RUN --calibrate-until T` again")
    if not path.exists():
        raise UserError(f"--law auto: {path} missing; run `wetshear laws RUN --calibrate-until T` first")
    sel = read_json(path, "law trial; run `wetshear laws RUN`").get("selection")
    if sel is None:
        sel = {}
    if not isinstance(sel, dict):
        raise UserError(f"--law auto: {path}: 'selection' is a {type(sel).__name__}, not the object `wetshear laws` "
                        "writes; run the law trial again")
    law = sel.get("law")
    if law is None or law == "":
        reason = sel.get("reason")
        reason = reason if isinstance(reason, str) and reason else "no reason recorded"
        raise UserError(f"--law auto: {path} selects no law ({reason[:200]}); force one with --law NAME")
    if not isinstance(law, str):
        raise UserError(f"--law auto: {path}: the selected law {law!r} is not a law name")
    try:
        laws.get(law)
    except laws.LawError as exc:
        raise UserError(f"--law auto: {path}: {exc}") from None
    return law, {**sel, "file": str(path)}


def law_from_args(a, run=None) -> tuple[str, dict]:
    """(law name, {parameter: value}) of --law / --param, checked (UserError otherwise); --law auto
    takes ``run``'s selected law (selected_law)."""
    name = a.law if a.law is not None else laws.DEFAULT
    if name == "auto":
        if run is None:
            raise UserError("--law auto: needs a run with a law trial (laws/laws.json)")
        name = selected_law(run)[0]
    try:
        law = laws.get(name)
        params = laws.parse_params(law, a.param)
    except laws.LawError as exc:
        raise UserError(str(exc)) from None
    if "C_liq" in params:
        raise UserError("--param C_liq: C_liq is calibrated (or given with --C-liq), not a law parameter")
    return name, params
