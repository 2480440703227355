# SPDX-License-Identifier: GPL-2.0-or-later
"""Projected wall time of a DEM scene on P ranks from measured rates (docs/scenes.md, "Cost of the
paper's own settings").  An extrapolation: only 1 and 2 ranks are measured.

LIGGGHTS splits the flat bed over `processors * * 1`: a px x py grid of subdomains in x and y
(the one of least subdomain perimeter, as LAMMPS chooses).  Two models of the parallel
efficiency E(P) = rate(P) / (P rate(1)):
- **constant**: E(P) = E2 = speed-up(1 -> 2) / 2 for every P (optimistic);
- **ghost shell**: the time per step of a rank grows with its ghost atoms, t ~ n_own (1 + c g),
  g = ghost / owned atoms of a subdomain with a ghost shell of width ``shell`` (d_p) around its
  inner faces (x is bounded by walls: no shell on the outer x faces; y is periodic: a shell on
  both y faces, also on 1 rank); c is fitted to the measured E2.  This degrades as the
  subdomains shrink towards the shell width.
``cost_table`` renders the docs' table from a plugin benchmark record (validation/bench/plugin.json).
Lengths in d_p, rates in particle-steps/s, times in s.
"""
from __future__ import annotations

import math


def grid(P: int, Lx: float, Ly: float) -> tuple[int, int]:
    """The px x py = P subdomain grid of least subdomain perimeter (ties: fewer cuts in y)."""
    best = None
    for px in range(1, P + 1):
        if P % px:
            continue
        py = P // px
        key = (Lx / px + Ly / py, py)
        if best is None or key < best[0]:
            best = (key, (px, py))
    return best[1]


def ghost_ratio(P: int, Lx: float, Ly: float, shell: float) -> float:
    """Ghost / owned atoms of one (interior-in-x) subdomain of the P-rank grid, uniform density;
    lengths in d_p."""
    px, py = grid(P, Lx, Ly)
    a, b = Lx / px, Ly / py
    ax = a + (2 * shell if px > 2 else shell if px == 2 else 0.0)
    return (ax * (b + 2 * shell) - a * b) / (a * b)


def fit_ghost_cost(E2: float, Lx: float, Ly: float, shell: float) -> float:
    """c of the ghost-shell model that gives the efficiency E2 at 2 ranks."""
    g1, g2 = ghost_ratio(1, Lx, Ly, shell), ghost_ratio(2, Lx, Ly, shell)
    # E2 = (1 + c g1) / (1 + c g2)  ->  c = (1 - E2) / (E2 g2 - g1)
    den = E2 * g2 - g1
    if not (0 < E2 <= 1) or den <= 0:
        raise ValueError(f"efficiency {E2!r} at 2 ranks: outside (0, 1] or not explained by ghost atoms")
    return (1 - E2) / den


def project(particle_steps: float, rate1: float, speedup2: float, ranks, Lx: float, Ly: float,
            shell: float = 1.5) -> list[dict]:
    """Per rank count: the subdomain grid and size (d_p), atoms per rank fraction, the two
    efficiencies and the projected wall times (s) for ``particle_steps`` of work at the 1-rank
    rate ``rate1`` (particle-steps/s) and the measured 1 -> 2 rank ``speedup2``."""
    E2 = speedup2 / 2.0
    c = fit_ghost_cost(E2, Lx, Ly, shell)
    g1 = ghost_ratio(1, Lx, Ly, shell)
    rows = []
    for P in ranks:
        px, py = grid(P, Lx, Ly)
        E_const = 1.0 if P == 1 else E2
        E_ghost = (1 + c * g1) / (1 + c * ghost_ratio(P, Lx, Ly, shell))
        rows.append({"ranks": P, "grid": [px, py], "subdomain_dp": [Lx / px, Ly / py],
                     "ghost_ratio": ghost_ratio(P, Lx, Ly, shell),
                     "efficiency_constant": E_const, "efficiency_ghost": E_ghost,
                     "wall_s_constant": particle_steps / (rate1 * P * E_const),
                     "wall_s_ghost": particle_steps / (rate1 * P * E_ghost)})
    return rows


def hours(s: float) -> str:
    """'7.4 h' or '23 min'."""
    return f"{s / 3600:.2g} h" if s >= 5400 else f"{math.ceil(s / 60):.0f} min"


def bench_rates(bench: dict, model: str = "liquid/migration") -> tuple[float, float, float]:
    """``model``'s 1-rank and 2-rank rates (particle-steps/s, LIGGGHTS' loop time) and its 1 -> 2
    rank speed-up (results/ratios/speed_up_2_over_1) in a `benchmarks/bench_plugin.py --json`
    record (validation/bench/plugin.json); one run per rank count."""
    rates = []
    for P in (1, 2):
        rows = [r for r in bench["results"]["runs"] if r["model"] == model and r["ranks"] == P]
        if len(rows) != 1:
            raise ValueError(f"{len(rows)} runs of {model!r} on {P} rank(s) in the bench record, not one")
        rates.append(float(rows[0]["rate"]))
    return rates[0], rates[1], float(bench["results"]["ratios"]["speed_up_2_over_1"][model])


def cost_table(bench: dict, atoms: float, steps: float, Lx: float, Ly: float, ranks=(1, 2, 16, 64),
               shell: float = 1.5, model: str = "liquid/migration") -> str:
    """The markdown of docs/scenes.md's projection (between its ``<!-- dem-cost-table -->`` lines;
    tests/workflow/test_dem_cost_docs.py keeps it equal to validation/bench/plugin.json): a line
    with ``model``'s 1 -> 2 rank speed-up and E2 from the bench record ``bench``, then per rank
    count the grid, the subdomain (d_p), the atoms per rank and the efficiency and wall time of
    both models (`project`, at the bench's 1-rank rate) for a scene of ``atoms`` x ``steps``
    particle-steps on an ``Lx`` x ``Ly`` d_p bed (ghost shell ``shell`` d_p)."""
    rate1, _, speedup2 = bench_rates(bench, model)
    rows = project(atoms * steps, rate1, speedup2, ranks, Lx, Ly, shell)

    def eff(e: float) -> str:
        return "1" if e == 1.0 else f"{e:.2f}"

    lines = [f"From the bench's `{model}` runs: 1 -> 2 rank speed-up {speedup2:.2f}, E2 = {speedup2 / 2:.2f}.", "",
             "| ranks | grid | subdomain (d_p) | atoms per rank | E (constant) | wall | E (ghost shell) | wall |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        (px, py), (a, b) = r["grid"], r["subdomain_dp"]
        lines.append(f"| {r['ranks']} | {px} x {py} | {a:g} x {b:g} | {atoms / r['ranks']:,.0f} | "
                     f"{eff(r['efficiency_constant'])} | {hours(r['wall_s_constant'])} | "
                     f"{eff(r['efficiency_ghost'])} | {hours(r['wall_s_ghost'])} |")
    return "\n".join(lines)
