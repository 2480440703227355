# SPDX-License-Identifier: GPL-2.0-or-later
"""Continuum benchmark (make bench-continuum; not a test).  Prints, measured in one run:

* full model 400 x 100 to t = 72: paper theta scheme (dt = 1e-4) vs fast scheme (adaptive
  TR-BDF2): wall seconds, x_c at z = 3.6 and 5.4, their ratio; the fast scheme against a tight
  (rtol = 1e-6) reference of the same grid;
* simplified model (400 cells) to t = 72 (fast and paper scheme);
* analytical x_c(t) curve of 100 times (drift closed form; x_e estimate; diffusion kernel).

Usage: python benchmarks/bench_continuum.py [--paper-t-end T] [--skip-paper] [--json PATH]
(--json: the numbers also as a record, benchmarks/record.py)
"""
from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from continuum import analytic as an
from continuum import profiles as pr
from continuum.features import peak_location
from continuum.solvers import solve_full, solve_simplified

from record import BenchRecord

Q0 = pr.Q0_PAPER
ZS = tuple(f * pr.H_FILL for f in pr.COMPARISON_HEIGHT_FRACTIONS)   # the paper's z = 3.6, 5.4 (docs/model.md §5)


def xc_full(res, it=-1):
    k = [int(np.argmin(np.abs(res.z - z))) for z in ZS]
    return peak_location(res.x, res.Q[it][k], Q0), res.z[k]


CPU = {}


def best_of(fn, n, key=None):
    """Best wall time of n runs (the CPU time of that run is kept in CPU[key]: the machine is shared)."""
    best, out = np.inf, None
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        w = time.perf_counter() - t0
        if w < best:
            best = w
            if key:
                CPU[key] = time.process_time() - c0
    return best, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paper-t-end", type=float, default=72.0, help="end time of the paper-scheme run")
    ap.add_argument("--skip-paper", action="store_true", help="skip the (minutes-long) paper-scheme run")
    ap.add_argument("--json", type=Path, help="also write the results here (benchmarks/record.py)")
    args = ap.parse_args()
    rec = BenchRecord("continuum")
    out = rec.results
    warnings.simplefilter("ignore")
    T = 72.0
    print("== full model, 400 x 100, t = 72 ==")
    fast_wall, fast = best_of(lambda: solve_full(times=[T]), 3, "fast")
    xf, zk = xc_full(fast)
    print(f"fast (TR-BDF2, rtol 3e-2): best of 3 {fast_wall:.3f} s wall ({CPU['fast']:.3f} s CPU); "
          f"steps {fast.info['steps']}, "
          f"factorisations {fast.info['factorisations']}, rejected {fast.info['rejected']}")
    print(f"  x_c(z={zk[0]:.2f}) = {xf[0]:.5f}, x_c(z={zk[1]:.2f}) = {xf[1]:.5f}; "
          f"mass drift {abs(fast.mass[-1] - fast.mass[0]) / fast.mass[0]:.2e}")
    out["full_fast"] = {"wall_s": fast_wall, "cpu_s": CPU["fast"], "steps": int(fast.info["steps"]),
                        "factorisations": int(fast.info["factorisations"]), "rejected": int(fast.info["rejected"]),
                        "z": [float(v) for v in zk], "x_c": [float(v) for v in xf],
                        "mass_drift": float(abs(fast.mass[-1] - fast.mass[0]) / fast.mass[0])}
    ref = solve_full(times=[T], rtol=1e-6)
    xr, _ = xc_full(ref)
    print(f"reference (TR-BDF2 rtol 1e-6, {ref.info['steps']} steps, {ref.wall_s:.1f} s): "
          f"x_c = {xr[0]:.5f}, {xr[1]:.5f}; fast vs reference: "
          f"{np.abs(xf / xr - 1).max() * 100:.4f} % (target < 0.1 %)")
    out["full_reference"] = {"rtol": 1e-6, "steps": int(ref.info["steps"]), "wall_s": ref.wall_s,
                             "x_c": [float(v) for v in xr], "fast_vs_reference": float(np.abs(xf / xr - 1).max())}
    if not args.skip_paper:
        tp = args.paper_t_end
        c0 = time.process_time()
        paper = solve_full(times=[tp], scheme="paper")
        CPU["paper"] = time.process_time() - c0
        xp, _ = xc_full(paper)
        out["full_paper"] = {"t_end": tp, "wall_s": paper.wall_s, "cpu_s": CPU["paper"], "steps": int(paper.info["steps"]),
                             "cfl_x": paper.info["cfl_x"], "cfl_z": paper.info["cfl_z"],
                             "positivity_number": paper.info["positivity_number"], "x_c": [float(v) for v in xp]}
        print(f"paper (theta f=1/2, dt=1e-4, dimension-split tridiagonal) to t = {tp:g}: "
              f"{paper.wall_s:.1f} s wall ({CPU['paper']:.1f} s CPU), {paper.info['steps']} steps, CFL_x {paper.info['cfl_x']:.3f}, "
              f"CFL_z {paper.info['cfl_z']:.3f}, positivity number {paper.info['positivity_number']:.3f}")
        if tp == T:
            print(f"  x_c = {xp[0]:.5f}, {xp[1]:.5f}; fast vs paper: {np.abs(xf / xp - 1).max() * 100:.4f} %; "
                  f"paper vs reference: {np.abs(xp / xr - 1).max() * 100:.4f} %")
            print(f"  wall ratio paper/fast = {paper.wall_s / fast_wall:.0f}; CPU ratio = {CPU['paper'] / CPU['fast']:.0f}")
            out["full_paper"].update(fast_vs_paper=float(np.abs(xf / xp - 1).max()),
                                     paper_vs_reference=float(np.abs(xp / xr - 1).max()),
                                     wall_ratio_paper_over_fast=paper.wall_s / fast_wall,
                                     cpu_ratio_paper_over_fast=CPU["paper"] / CPU["fast"])
        else:
            est = paper.wall_s * T / tp
            print(f"  (extrapolated to t = 72: {est:.0f} s; ratio paper/fast ~ {est / fast_wall:.0f})")
    print("== full vs simplified (paper grid, fast scheme), t = 18, 36, 72 ==")
    tt = [18.0, 36.0, 72.0]
    full = solve_full(times=tt)
    out["full_vs_simplified"] = {"t": tt, "rows": []}
    for z in ZS:
        k = int(np.argmin(np.abs(full.z - z)))
        simp = solve_simplified(times=tt, W=float(full.W[k]))
        xf, xs = peak_location(full.x, full.Q[:, k, :], Q0), peak_location(simp.x, simp.Q, Q0)
        from continuum.features import accumulated_liquid as acc
        pf, ps = acc(full.x, full.Q[:, k, :], Q0), acc(simp.x, simp.Q, Q0)
        print(f"z = {full.z[k]:.2f} (W = {full.W[k]:.3f}): x_c full/simplified - 1 = "
              + ", ".join(f"{v * 100:+.2f} %" for v in xf / xs - 1)
              + "; phi full/simplified - 1 = " + ", ".join(f"{v * 100:+.1f} %" for v in pf / ps - 1))
        out["full_vs_simplified"]["rows"].append({"z": float(full.z[k]), "W": float(full.W[k]),
                                                  "x_c_rel": [float(v) for v in xf / xs - 1],
                                                  "phi_rel": [float(v) for v in pf / ps - 1]})
    print("== simplified model, 400 cells, W = W(3.6), t = 72 ==")
    W = float(pr.band_width(3.6))
    sw, s = best_of(lambda: solve_simplified(times=[T], W=W), 20, "simp")
    print(f"fast: best of 20 {sw * 1e3:.2f} ms wall ({CPU['simp'] * 1e3:.2f} ms CPU); x_c = {peak_location(s.x, s.Q[-1], Q0):.5f}")
    out["simplified_fast"] = {"W": W, "wall_s": sw, "cpu_s": CPU["simp"], "x_c": float(peak_location(s.x, s.Q[-1], Q0))}
    sp_wall, sp = best_of(lambda: solve_simplified(times=[T], W=W, scheme="paper"), 1)
    print(f"paper (dt=1e-4, 720000 steps): {sp_wall:.2f} s; x_c = {peak_location(sp.x, sp.Q[-1], Q0):.5f}")
    out["simplified_paper"] = {"wall_s": sp_wall, "x_c": float(peak_location(sp.x, sp.Q[-1], Q0))}
    print("== analytical, W = 3, 100 times in [0.72, 72], 400 cells ==")
    t = np.linspace(0.72, 72.0, 100)
    x = (np.arange(400) + 0.5) * 30.0 / 400
    dw, xc = best_of(lambda: peak_location(x, an.drift_solution(x, t, W=3.0), Q0), 5, "drift")
    print(f"drift x_c(t) curve: best of 5 {dw * 1e3:.1f} ms wall ({CPU['drift'] * 1e3:.1f} ms CPU); x_c(72) = {xc[-1]:.4f}")
    out["analytic_drift"] = {"wall_s": dw, "cpu_s": CPU["drift"], "x_c_72": float(xc[-1])}
    ew, xe = best_of(lambda: an.drift_peak_estimate(t, W=3.0), 5)
    print(f"drift estimate x_e(t) curve: best of 5 {ew * 1e3:.2f} ms; x_e(72) = {xe[-1]:.4f}")
    out["analytic_drift_estimate"] = {"wall_s": ew, "x_e_72": float(xe[-1])}
    fw, xd = best_of(lambda: peak_location(x, an.diffusion_solution(x, t, W=3.0), Q0), 5, "diff")
    print(f"diffusion x_c(t) curve (all times in one call): best of 5 {fw * 1e3:.1f} ms wall "
          f"({CPU['diff'] * 1e3:.1f} ms CPU); x_c(72) = {xd[-1]:.4f}")
    out["analytic_diffusion"] = {"wall_s": fw, "cpu_s": CPU["diff"], "x_c_72": float(xd[-1])}
    lw, xl = best_of(lambda: peak_location(x, np.array([an.diffusion_solution(x, tt, W=3.0) for tt in t]), Q0), 3)
    dw_, xdd = best_of(lambda: peak_location(x, np.array([an.diffusion_solution_direct(x, tt, W=3.0) for tt in t]), Q0), 1)
    print(f"  one call per time: best of 3 {lw * 1e3:.1f} ms; dense erfc tables (diffusion_solution_direct): "
          f"{dw_ * 1e3:.0f} ms; x_c(72) = {xl[-1]:.4f}, {xdd[-1]:.4f}")
    out["analytic_diffusion"].update(per_time_wall_s=lw, direct_wall_s=dw_)
    rec.write(args.json)


if __name__ == "__main__":
    main()
