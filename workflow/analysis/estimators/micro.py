# SPDX-License-Identifier: GPL-2.0-or-later
"""micro: C_liq from the DEM's own microphysics, no continuum model (coarse_grain.hops).

From the burst stage (dem/dumps/burst/: the shear continued after the main run with dumps
every ``time.burst_dump_interval_s``), in the band centre |x| < W(z)/2, margin <= z <= H -
margin:

- C*_hop = nu <dx^2> / 2: nu = volume-weighted rupture rate per unit strain, <dx^2> = mean
  squared x-displacement of the ruptured liquid per hop (contact point -> receiving bridges'
  contact points, or the particle centre for a film), lengths in d_p;
- C*_self = D_p / (gdot d_p^2): the free particles' self-diffusion in x, which carries their
  films and bridges;
- their sum is the liquid's diffusivity per unit strain, D_liq = C* gdot.

gdot (1/s) is the local shear rate measured from the CG v_y (cg/fields.h5, the second half of
the windows: steady shear): v_y folded antisymmetrically onto the half cell and differentiated
in x, interpolated at each bridge / particle.  That is the DEM's own (kernel-broadened) shear
rate, the one the erf convention of (2.2) stands for; the continuum's gdot in the paper's
convention differs, so C_liq (paper) = C*_sum x <gdot_CG> / <gdot_paper>, the ratio of the two
shear rates averaged over the band's liquid (about 1/sqrt(2) when the erf fit is good), and
C_liq_erf = sqrt(2) C_liq.  Errors: bootstrap over burst intervals (hops) and over particles
(self-diffusion), added in quadrature.  Conditioning: the band |x| < W/2 with W(z) scaled by
1.1 / 0.9 (the conversion ratio follows W).
"""
from __future__ import annotations

import math
import warnings

from pathlib import Path

import numpy as np

from continuum.grid import bulk_rows
from coarse_grain.dump_reader import DumpFormatError, expand_glob
from coarse_grain.hops import hop_statistics, read_frames, self_diffusion
from coarse_grain.smoothing import fold_matrix
from workflow import layout
from workflow.analysis.estimators.result import EstimatorResult, Unavailable, relative_change
from workflow.errors import UserError
from workflow.records import RunRecord

SCALES = (1.1, 0.9)


def burst_paths(run_dir) -> tuple[list[str], list[str]]:
    d = layout.burst_dumps_dir(run_dir)
    atoms = sorted(d.glob("atoms.*.txt"))
    if not atoms:
        raise Unavailable(f"{d}: no burst dumps (set time.burst_duration_s in the scene and rerun the DEM)")
    try:
        inside = str(Path(run_dir))            # only the run's own regular files (no link out of it)
        return (expand_glob(str(d / "atoms.*.txt"), "burst atoms dump", inside=inside),
                expand_glob(str(d / "bridges.*.txt"), "burst bridges dump", inside=inside))
    except (FileNotFoundError, ValueError) as exc:
        raise UserError(str(exc)) from None


def cg_shear_rate(dem):
    """(z_nd, x_half_nd, gdot (nz, nxh) in 1/s) from the CG v_y of the second half of the windows."""
    raw = dem.raw
    vy = raw.get("vy_m_s")
    if vy is None:
        raise Unavailable(f"{dem.paths['cg']}: no v_y dataset to measure the shear rate from")
    vy = np.asarray(vy, float)
    nt = vy.shape[0]
    late = vy[nt // 2:] if nt > 1 else vy
    with warnings.catch_warnings():               # rows above the bed are NaN in every window
        warnings.simplefilter("ignore", RuntimeWarning)
        v = np.nanmean(late, axis=0)
    x = np.asarray(raw["x_full_m"], float)
    xh, P = fold_matrix(x)
    v = np.nan_to_num(v * np.sign(x)[None, :])          # antisymmetric about the slit
    vh = v @ P.T
    g = np.gradient(vh, xh, axis=1)
    sc = dem.scales
    return sc.length_to_nd(np.asarray(raw["z_m"], float)), sc.length_to_nd(xh), g


def free_types(run_json: RunRecord) -> tuple[int, ...]:
    types = (run_json.geometry or {}).get("types") or {}
    free = tuple(int(k) for k, v in types.items() if str(v).startswith("free"))
    return free or (1,)


def estimate(ctx) -> EstimatorResult:
    from scipy.interpolate import RegularGridInterpolator

    dem, setup = ctx.dem, ctx.setup
    rj = ctx.run_json
    if rj is None:
        raise Unavailable("needs the run folder (its run.json and burst dumps)")
    atoms, bridges = burst_paths(ctx.run_dir)
    # the burst dumps are the run's: every timestep run.json's burst lists, no other (a missing
    # or stray snapshot changes the hop rate; workflow/dem/dump_check.py)
    burst = rj.burst or {}
    if isinstance(burst.get("dump_steps"), list):
        from workflow.dem.dump_check import check_steps
        where = str(layout.burst_dumps_dir(ctx.run_dir))
        check_steps(atoms, burst["dump_steps"], complete=True, what="burst atoms", where=where)
        check_steps(bridges, burst["dump_steps"], complete=True, what="burst bridges", where=where)
    dt = rj.require("dt")                   # > 0: checked by the record
    names = rj.bridges_columns
    from coarse_grain.bridges import BridgeColumns
    cols = None
    if isinstance(names, list):
        alias = {"id_i": "idi", "id_j": "idj", "bridge_volume": "vb"}
        keys = {alias.get(n, n): k + 1 for k, n in enumerate(names)}
        cols = BridgeColumns(**{k: keys[k] for k in ("xi", "yi", "zi", "xj", "yj", "zj", "idi", "idj", "vb")
                                if k in keys})
    try:
        frames = read_frames(atoms, bridges, dt=float(dt), length=dem.scales.d_p, bridge_columns=cols)
    except DumpFormatError as exc:
        raise UserError(str(exc)) from None
    zc, xc, g = cg_shear_rate(dem)
    interp = RegularGridInterpolator((zc, xc), g, bounds_error=False, fill_value=None)

    def gdot(x, z):
        return interp(np.stack([np.asarray(z, float), np.abs(np.asarray(x, float))], axis=-1))

    from continuum.profiles import shear_rate

    def paper_gdot(x, z, f):                           # (2.2), paper prefactor, in 1/s
        W = np.asarray(setup.W_at(z), float) * f
        return np.asarray(shear_rate(np.abs(x), W, V=dem.V, convention="paper"), float) * dem.scales.shear_rate_1_s

    def one(f):
        def band(x, z):
            return (np.abs(x) < setup.W_at(z) * f / 2) & bulk_rows(z, dem.H, ctx.margin)
        hs = hop_statistics(frames, band, gdot)
        est = hs.estimate()
        sd = self_diffusion(frames, band, gdot, types=free_types(rj))
        f0 = frames[0]
        vol = np.concatenate([f0.vb, f0.centre_liquid])
        bx, bz = np.concatenate([f0.bx, f0.x]), np.concatenate([f0.bz, f0.z])
        inb = band(bx, bz)
        ratio = float(np.sum(vol[inb] * gdot(bx[inb], bz[inb])) / np.sum(vol[inb] * paper_gdot(bx[inb], bz[inb], f)))
        return hs, est, sd, ratio

    hs, est, sd, ratio = one(1.0)
    err = hs.bootstrap(seed=0)
    C_sum = est["C_hop"] + sd["C_self"]
    C_sum_err = math.hypot(err["C_hop_err"], sd["C_self_err"])
    cond = {}
    for f in SCALES:
        _, e2, s2, r2 = one(f)
        cond[f"W*{f:g}"] = relative_change((e2["C_hop"] + s2["C_self"]) * r2, C_sum * ratio)
    t = np.array([fr.t for fr in frames])
    extras = {
        "C_hop": est["C_hop"], "C_hop_err": err["C_hop_err"], "C_self": sd["C_self"], "C_self_err": sd["C_self_err"],
        "C_sum": C_sum, "C_sum_err": C_sum_err,
        "C_star_units": "per unit strain of gdot_CG (the DEM's shear rate; ~ the erf convention), d_p^2",
        "nu": est["nu"], "nu_err": err["nu_err"], "dx2": est["dx2"], "dx2_err": err["dx2_err"],
        "film_fraction": est["film_fraction"], "bridge_fraction": 1.0 - est["film_fraction"],
        "ruptures": int(hs.events.sum()), "snapshots": len(frames), "interval_s": float(np.median(np.diff(t))),
        "duration_s": float(t[-1] - t[0]),
        "gdot": {"used": "CG v_y: d/dx of the antisymmetric part of v_y, mean of the second half of the CG "
                         "windows, at each bridge / particle",
                 "band_mean_1_s": sd["gdot"], "paper_over_cg": 1.0 / ratio, "strain_of_burst": sd["strain"]},
        "D_p_m2_s": sd["D_p"] * dem.scales.d_p ** 2, "self_particles": sd["n_particles"],
        "self_fit_lags_s": sd["fit_lags_s"], "band": "|x| < W(z)/2, "
        f"{ctx.margin} <= z <= H - {ctx.margin}",
    }
    return EstimatorResult(name="micro", C_liq=C_sum * ratio, C_liq_err=C_sum_err * ratio, conditioning=cond,
                           extras=extras,
                           method="rupture hops nu <dx^2>/2 plus particle self-diffusion D_p/gdot in the band, "
                                  "from the burst dumps; converted to the paper's gdot")
