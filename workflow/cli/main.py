"""The `wetshear` command line: a thin dispatcher over one module per command group.

Each command module defines ``add_arguments(parser)`` and ``run(args) -> int``.
Bad input is reported as one line ``wetshear: error: ...`` with exit code 2; modules
signal it by raising ``UserError`` (or ValueError / FileNotFoundError with a message
that names the offending file, field or value).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from workflow.errors import UserError

# command name -> (module, one-line help).  Modules are imported lazily so that
# `wetshear --help` stays fast and a broken optional part cannot break the others.
COMMANDS: dict[str, tuple[str, str]] = {
    "continuum": ("workflow.cli.continuum", "solve the full (2D) or simplified (1D) continuum model"),
    "analytic": ("workflow.cli.analytic", "analytical drift or diffusion solution of the simplified model"),
    "dem": ("workflow.cli.dem", "run a split-bottom DEM scene on LIGGGHTS (dem run SCENE)"),
    "cg": ("workflow.cli.cg", "coarse-grain LIGGGHTS dumps into HDF5 fields"),
    "fit": ("workflow.cli.fit", "fit v_y(x) by erf -> W(z) and (W_top, H, alpha)"),
    "calibrate": ("workflow.cli.calibrate", "calibrate C_liq of the continuum model against a DEM run"),
    "report": ("workflow.cli.report", "write the validation report of a run"),
    "study": ("workflow.cli.study", "speed-accuracy study of every tier"),
    "predict": ("workflow.cli.predict", "pick the cheapest tier within a tolerance"),
    "dem-settings": ("workflow.cli.dem_settings", "the DEM's speed-accuracy trade over scored DEM runs "
                     "(seed spread, settings against the finest)"),
    "render": ("workflow.cli.render", "picture (PNG) or movie of the DEM snapshots, rendered with OVITO"),
    "export": ("workflow.cli.export", "ship a finished run's reference data (validation/SCENE)"),
    "reference-report": ("workflow.cli.reference_report", "rebuild a scene's report from its shipped reference data"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wetshear",
        description="Liquid migration in sheared wet granular media: DEM (LIGGGHTS), "
        "coarse graining, continuum drift/diffusion model and validation.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (modname, helptext) in COMMANDS.items():
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name != modname:
                raise
            continue  # command not built yet
        p = sub.add_parser(name, help=helptext, description=helptext)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (UserError, ValueError, FileNotFoundError, KeyError) as exc:
        msg = exc.args[0] if exc.args else str(exc)
        print(f"wetshear {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"wetshear {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
