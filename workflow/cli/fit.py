# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear fit`: erf fits of v_y(x) at each height -> W(z), then (W_top, H, alpha) of (2.1).

    wetshear fit FILE.h5 [--json] [--out FIT.json]
    wetshear fit RUN_DIR          (reads cg/fields.h5, writes cg/fit.json)

Lengths in the dump's unit; z measured from the bottom of the CG grid (or --z0).
"""
from __future__ import annotations

import math
from pathlib import Path

from workflow.atomic import dumps
from workflow.cli.args import add_convention, output_file
from workflow.errors import UserError, user_errors
from workflow.records import FitRecord


def add_arguments(p) -> None:
    p.add_argument("source", metavar="FILE.h5|RUN_DIR", help="a `wetshear cg` HDF5 file or a run directory")
    p.add_argument("--json", action="store_true", help="print the fit as JSON on stdout")
    p.add_argument("--out", metavar="FIT.json", help="also write the JSON here (RUN_DIR: cg/fit.json)")
    p.add_argument("--t-min", type=float, help="use only windows with t >= T_MIN (unit of the file's t)")
    p.add_argument("--t-max", type=float, help="use only windows with t <= T_MAX")
    p.add_argument("--z0", type=float, help="height of the bottom (default: bottom of the CG grid; "
                                            "RUN_DIR: 0, the plate top)")
    p.add_argument("--bed-fraction", type=float, default=0.5,
                   help="fit rows whose max solid fraction >= this x the overall max (default 0.5)")
    p.add_argument("--z-min", type=float, help="fit (2.1) on heights z - z0 > Z_MIN only (default: one kernel "
                                               "width, below which W is the kernel's own width)")
    p.add_argument("--gdot", metavar="GDOT.h5",
                   help="also write the fitted shear rate gdot(x, z) on the CG grid (x, z - z0) to this HDF5 file")
    add_convention(p, "erf", " of the --gdot file, erf being d/dx of the fitted erf")
    p.add_argument("--deconvolve", action="store_true",
                   help="report sqrt(W^2 - 2 w^2), W before the smoothing by the kernel of std w")


def run(args) -> int:
    from coarse_grain.fits import fit_shear_band
    from coarse_grain.hdf5 import read_fields

    src = Path(args.source)
    out = output_file(args.out, "--out")
    gdot = output_file(args.gdot, "--gdot", (".h5", ".hdf5"))
    z0 = args.z0
    run_dir = None
    from workflow.cli.run_arg import _probe

    if _probe(src, Path.is_dir) or not src.suffix:      # a hostile path: one line, not a traceback
        from workflow import layout
        from workflow.cli.run_arg import resolve_run

        run_dir = resolve_run(args.source, need=layout.cg_file,
                              what="coarse-grained fields; run `wetshear cg RUN_DIR`")
        src = layout.cg_file(run_dir)
        out = out or layout.fit_file(run_dir)
        z0 = 0.0 if z0 is None else z0  # wetshear runs: plate top at z = 0
    if not 0 < args.bed_fraction <= 1:
        raise UserError(f"--bed-fraction must be in (0, 1], got {args.bed_fraction}")
    if run_dir is not None:
        from workflow.locks import acquire
        acquire(run_dir, "fit")  # one fit per run folder (workflow/locks.py)
    with user_errors(ValueError, FileNotFoundError):      # not an HDF5 file, missing, no window in range
        cg = read_fields(src)
        fit = fit_shear_band(cg, t_min=args.t_min, t_max=args.t_max, z0=z0,
                             bed_fraction=args.bed_fraction, deconvolve=args.deconvolve, z_min=args.z_min)
    data = FitRecord.of(fit, src).to_json()
    if gdot is not None and not fit.band.ok and len(fit.z) < 2:  # refused before any output is written
        raise UserError(f"--gdot: the W(z) fit failed ({fit.band.reason}) and fewer than 2 heights were "
                        "measured; no shear rate to write")
    if out is not None:
        from workflow.atomic import write_json

        write_json(out, data)
    if gdot is not None:
        from coarse_grain.fits import shear_rate_record
        from coarse_grain.hdf5 import write_gdot

        z_rows, rate, attrs = shear_rate_record(cg, fit, args.convention)
        write_gdot(gdot, cg.x, z_rows, rate, attrs)
    if args.json:
        print(dumps(data))
    else:
        b = fit.band
        fmt = lambda v, e: f"{v:.4g} +- {e:.2g}" if math.isfinite(v) else "n/a"  # noqa: E731
        print(f"wetshear fit: {len(fit.z)} heights fitted; W_top = {fmt(b.W_top, b.W_top_err)}, "
              f"H = {fmt(b.H, b.H_err)}, alpha = {fmt(b.alpha, b.alpha_err)}"
              + ("" if b.ok else f" (band fit failed: {b.reason})") + (f"; wrote {out}" if out else ""))
    return 0
