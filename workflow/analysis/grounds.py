# SPDX-License-Identifier: GPL-2.0-or-later
"""What grounds the transport laws, measured from a run's dumps over time (docs/workflow.md,
"Transport laws"; docs/model.md §7).

From the regular dumps of the shear (dumps/atoms.*.txt, bridges.*.txt), split into quarters of
the shear, with coarse_grain.hops (the micro estimator's machinery, there on the dense burst):

- nu: the volume-weighted rupture rate of the wet bridges per unit strain in the band centre
  (|x| < W(z)/2, 1 d_p from plate and surface).  Seen at the dump interval, a bridge that breaks
  and forms again between two dumps is not counted: nu here is a lower bound of the rate, whose
  change over the run is the measurement (the grounds of the ageing law);
- k = D_self / (gdot d_p^2): the particles' self-diffusion across the band (x), per unit strain,
  in the band centre and on its flanks (W/2 <= |x| < 3W/2), against the local shear rate (the
  grain-carried law's D/C compares with it);
- the band centre's solid fraction, first window and last quarter (the CG phi field).
Errors: bootstraps over the rupture events and over the particles (coarse_grain.hops).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.errors import UserError

QUARTERS = 4


def _paths(run: Path) -> tuple[list[str], list[str]]:
    """The run's own regular dump files (coarse_grain.dump_reader.expand_glob inside=RUN: no
    symbolic link, nothing resolving outside the run, no pipe or device; refused before any is read)."""
    from coarse_grain.dump_reader import expand_glob

    d = layout.dumps_dir(run)
    if d.is_symlink() or (d.exists() and not d.is_dir()):
        raise UserError(f"{d}: not the run's own dumps folder (a symbolic link or a file); the grounds read only "
                        "the run's own dumps")
    try:
        return (expand_glob(str(d / "atoms.*.txt"), "atoms dump", inside=str(run)),
                expand_glob(str(d / "bridges.*.txt"), "bridges dump", inside=str(run)))
    except (FileNotFoundError, ValueError) as exc:
        raise UserError(str(exc)) from None


def check_inputs(run: Path) -> None:
    """What the grounds read besides the CG fields, checked before anything is written: the
    run's dumps (_paths) and run.json's time step."""
    from workflow.records import RunRecord

    _paths(Path(run))
    rj = RunRecord.from_json(layout.run_json(run))
    dt = rj.require("dt")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise UserError(f"{layout.run_json(run)}: dt = {dt!r}; the time step must be a number > 0")


def _check_frames(frames, atoms: list[str]) -> None:
    """Every snapshot the statistics use holds finite numbers and the first snapshot's particles
    (a damaged dump would otherwise enter as a NaN dropped by every mask, or a particle lost)."""
    import numpy as np

    first = frames[0].ids
    for f in frames:
        where = next((p for p in atoms if Path(p).name == f"atoms.{f.step}.txt"), f"timestep {f.step}")
        for name in ("x", "z", "centre_liquid", "bx", "bz", "vb"):
            v = np.asarray(getattr(f, name), float)
            if v.size and not np.all(np.isfinite(v)):
                raise UserError(f"{where}: a value of {name} that is not a finite number (timestep {f.step}); "
                                "a damaged dump")
        if f.ids.size != first.size or not np.array_equal(f.ids, first):
            raise UserError(f"{where}: {f.ids.size} particles at timestep {f.step}, the first snapshot has "
                            f"{first.size} (other ids); the grounds follow the same particles through the shear")


def grounds(run: Path) -> dict:
    """grounds.json of ``run`` (a finished run with cg and fit done)."""
    from scipy.interpolate import RegularGridInterpolator

    from coarse_grain.dump_reader import DumpFormatError
    from coarse_grain.hops import hop_statistics, read_frames, self_diffusion
    from continuum.grid import bulk_rows
    from continuum.profiles import W_MIN
    from workflow.analysis.compare import SURFACE_MARGIN
    from workflow.analysis.continuum_setup import band_rows
    from workflow.analysis.estimators.drain import centre_mask
    from workflow.analysis.estimators.micro import cg_shear_rate, free_types
    from workflow.analysis.inputs import load
    from workflow.records import RunRecord

    t0 = time.perf_counter()
    run = Path(run)
    dem = load(run)
    rj = RunRecord.from_json(layout.run_json(run))
    dt = float(rj.require("dt"))
    atoms, bridges = _paths(run)
    try:
        frames = read_frames(atoms, bridges, dt=dt, length=dem.scales.d_p)
    except DumpFormatError as exc:           # it may quote a damaged line: one line, its controls escaped
        raise UserError("".join(c if c.isprintable() else repr(c)[1:-1] for c in str(exc))) from None
    t_shear = float(dem.raw["t_shear_s"])
    frames = [f for f in frames if f.t >= t_shear - 1e-9]
    if frames:
        _check_frames(frames, atoms)
    if len(frames) < 2 * QUARTERS:
        raise UserError(f"{layout.dumps_dir(run)}: {len(frames)} dumps of the shear; the grounds need >= {2 * QUARTERS}")
    z_rows = np.linspace(0.0, dem.H, 64)
    W_rows, _ = band_rows(dem, z_rows, W_MIN)

    def W_at(z):
        return np.interp(np.asarray(z, float), z_rows, W_rows)

    zc, xc, g = cg_shear_rate(dem)
    interp = RegularGridInterpolator((zc, xc), g, bounds_error=False, fill_value=None)

    def gdot(x, z):
        return interp(np.stack([np.asarray(z, float), np.abs(np.asarray(x, float))], axis=-1))

    def centre(x, z):
        return (np.abs(x) < W_at(z) / 2) & bulk_rows(z, dem.H, SURFACE_MARGIN)

    def flank(x, z):
        a = np.abs(x)
        return (a >= W_at(z) / 2) & (a < 1.5 * W_at(z)) & bulk_rows(z, dem.H, SURFACE_MARGIN)

    types = free_types(rj)
    edges = np.linspace(0, len(frames), QUARTERS + 1).astype(int)
    quarters = []
    for q in range(QUARTERS):
        fr = frames[edges[q]:edges[q + 1]]
        hs = hop_statistics(fr, centre, gdot)
        est, err = hs.estimate(), hs.bootstrap(seed=0)
        row = {"t_s": [fr[0].t - t_shear, fr[-1].t - t_shear], "snapshots": len(fr),
               "interval_s": float(np.median(np.diff([f.t for f in fr]))),
               "nu": est["nu"], "nu_err": err["nu_err"], "ruptures": int(hs.events.sum())}
        for name, band in (("centre", centre), ("flank", flank)):
            try:
                sd = self_diffusion(fr, band, gdot, types=types)
            except (ValueError, ZeroDivisionError) as exc:
                row[f"k_{name}"] = None
                row[f"k_{name}_why"] = str(exc)
                continue
            row[f"k_{name}"], row[f"k_{name}_err"] = sd["C_self"], sd["C_self_err"]
            row[f"gdot_{name}_1_s"] = sd["gdot"]
        quarters.append(row)
    mask = centre_mask(dem.x, dem.z, W_at(dem.z), dem.H, SURFACE_MARGIN)
    phi = None
    if dem.phi is not None and mask.any():
        p = (np.asarray(dem.phi) * mask).sum(axis=(1, 2)) / mask.sum()
        tail = p[-max(1, p.size // 4):]
        phi = {"first": float(p[0]), "last_quarter": float(tail.mean()),
               "last_quarter_err": float(tail.std(ddof=1) / math.sqrt(tail.size)) if tail.size > 1 else None,
               "change": float(tail.mean() - p[0]), "per_window": p.tolist()}
    nu = [q["nu"] for q in quarters]
    return {"schema": "wetshear-grounds/1", "run": run.name, "quarters": quarters, "band_solid_fraction": phi,
            "nu_last_over_first": (nu[-1] / nu[0]) if nu[0] > 0 else None,
            "definitions": {
                "nu": "volume-weighted rupture rate per unit strain of the CG shear rate, band centre |x| < W/2, "
                      "at the dump interval (a lower bound; workflow/analysis/grounds.py)",
                "k": "D_self / (gdot d_p^2), the particles' x self-diffusion per unit strain; centre |x| < W/2, "
                     "flank W/2 <= |x| < 3W/2",
                "band_solid_fraction": "CG solid fraction over |x| < W/sqrt(2), 1 d_p from plate and surface"},
            "wall_s": time.perf_counter() - t0}
