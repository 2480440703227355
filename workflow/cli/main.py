# SPDX-License-Identifier: GPL-2.0-or-later
"""The `wetshear` command line: a thin dispatcher over one module per command.

Each command module defines ``add_arguments(parser)`` and ``run(args) -> int``.  Bad input is
reported as one line ``wetshear CMD: error: ...`` with exit code 2: modules signal it by raising
``UserError`` (workflow.errors; the errors that continuum/ and coarse_grain/ raise deliberately
on bad input are converted where the command calls them, ``user_errors``), and argparse's own
errors (an unknown option, a value outside its choices) take the same one-line form.  Any
other exception is a bug and propagates with its traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from workflow.cli.args import check_finite
from workflow.errors import UserError
from workflow.locks import release_all

# command name -> (module, one-line help).  The pipeline's stages (docs/workflow.md) are the
# commands dem, cg, fit, calibrate, continuum, study, variants and report; the modules are
# imported when the parser is built (every command exists: a missing module is an error).
COMMANDS: dict[str, tuple[str, str]] = {
    "dem": ("workflow.cli.dem", "run a split-bottom DEM scene on LIGGGHTS (dem run SCENE)"),
    "cg": ("workflow.cli.cg", "coarse-grain LIGGGHTS dumps into HDF5 fields"),
    "fit": ("workflow.cli.fit", "fit v_y(x) by erf -> W(z) and (W_top, H, alpha)"),
    "calibrate": ("workflow.cli.calibrate", "calibrate C_liq of the continuum model against a DEM run"),
    "ensemble": ("workflow.cli.ensemble", "aggregate the calibrations of a scene's seed runs (mean, standard "
                 "error, spread over seeds)"),
    "continuum": ("workflow.cli.continuum", "the calibrated continuum runs of a run (continuum RUN), or the "
                  "full (2D) / simplified (1D) continuum model on its own (continuum --model ...)"),
    "forecast": ("workflow.cli.forecast", "calibrate on the first seconds of a DEM run and forecast the rest "
                 "(scored against the DEM)"),
    "forecast-trade": ("workflow.cli.forecast_trade", "forecast error against the DEM length a calibration needs, "
                       "over a scene's seed runs (forecast.json and its figure)"),
    "closure": ("workflow.cli.closure", "C_liq* and W(z) of a material without a DEM: the closure fitted over a "
                "design of DEM runs (closure fit), and a scene's prediction with its interval (closure predict)"),
    "grounds": ("workflow.cli.grounds", "what grounds the transport laws: rupture rate per unit strain, grain "
                "self-diffusion against the local shear rate and band solid fraction over the shear (laws/grounds.json)"),
    "laws": ("workflow.cli.laws", "which transport law runs require: every law fitted and scored on held-out "
             "windows in x_c and the band-centre liquid D(t), the simplest good enough selected (laws/laws.json)"),
    "sweep": ("workflow.cli.sweep", "one-parameter-at-a-time sensitivity of W(z) and C_liq to the scene's "
              "material and shear (runs/BASE-sweep/sweep.json)"),
    "study": ("workflow.cli.study", "speed-accuracy study of every tier"),
    "variants": ("workflow.cli.variants", "calibrate and score the beyond-the-paper variants of a run"),
    "report": ("workflow.cli.report", "write the validation report of a run"),
    "predict": ("workflow.cli.predict", "pick the cheapest tier within a tolerance"),
    "dem-settings": ("workflow.cli.dem_settings", "the DEM's speed-accuracy trade over scored DEM runs "
                     "(seed spread, settings against the finest)"),
    "render": ("workflow.cli.render", "picture (PNG) or movie of the DEM snapshots, rendered with OVITO"),
    "analytic": ("workflow.cli.analytic", "analytical drift or diffusion solution of the simplified model"),
    "export": ("workflow.cli.export", "ship a finished run's reference data (validation/SCENE)"),
    "reference-report": ("workflow.cli.reference_report", "rebuild a scene's report from its shipped reference data"),
}


class _Parser(argparse.ArgumentParser):
    """argparse with the project's one-line error form: ``PROG: error: MESSAGE``, exit 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="wetshear",
        description="Liquid migration in sheared wet granular media: DEM (LIGGGHTS), "
        "coarse graining, continuum drift/diffusion model and validation.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (modname, helptext) in COMMANDS.items():
        mod = importlib.import_module(modname)
        p = sub.add_parser(name, help=helptext, description=helptext)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _parser=p)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        check_finite(args, args._parser)  # no NaN/inf reaches a command through a float option
        return int(args._run(args) or 0)
    except UserError as exc:
        msg = exc.args[0] if exc.args else str(exc)
        print(f"wetshear {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"wetshear {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (`wetshear ... | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        release_all()  # the stage locks the command took (workflow/locks.py)


if __name__ == "__main__":
    sys.exit(main())
