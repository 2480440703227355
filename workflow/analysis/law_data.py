# SPDX-License-Identifier: GPL-2.0-or-later
"""The measured data a transport law needs (continuum.laws: TransportLaw.needs), from a run.

- ``n_rows`` (law depth): n(z) = N_c(z) / <N_c> on the continuum rows, the wet-contact number
  (liquid bridges per particle, each bridge counted at both particles' heights) that the cg
  stage measured in the DEM dumps after the start of shearing (workflow.analysis.contacts,
  cg/fields.h5), interpolated between the slab centres and normalised to mean 1 over the rows.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from continuum import laws
from workflow import layout
from workflow.analysis import contacts
from workflow.errors import UserError


def depth_profile(run: Path, dem, z_cells: np.ndarray) -> dict:
    """{"z_bins", "N_c", "n_rows"}: n(z) on the continuum rows ``z_cells`` (see the module docstring)."""
    prof = contacts.read(run)
    edges = dem.scales.length_to_nd(prof.z_edges)
    nc = prof.contact_number
    centres = 0.5 * (edges[1:] + edges[:-1])
    ok = np.isfinite(nc) & (nc > 0)
    if ok.sum() < 2:
        raise UserError(f"{layout.cg_file(run)}: too few wet contacts to measure N_c(z)")
    n = np.interp(z_cells, centres[ok], nc[ok])
    return {"z_bins": centres.tolist(), "N_c": nc.tolist(), "n_rows": (n / n.mean()).tolist()}


def rupture_rate(run: Path, dem, z_cells) -> dict:
    """{"t": non-dimensional times, "nu_rel": nu/nu(first)} of the band centre's rupture rate per
    quarter of the shear (workflow.analysis.grounds; laws/grounds.json reused when it is there),
    each quarter's rate at its mid-time."""
    from workflow.analysis.grounds import grounds
    from workflow.records import read_json

    gf = layout.laws_dir(run) / "grounds.json"
    g = read_json(gf, "grounds") if gf.exists() else grounds(run)
    q = g["quarters"]
    nu = np.array([r["nu"] for r in q], float)
    if not (nu.size and np.all(np.isfinite(nu)) and nu[0] > 0 and np.all(nu > 0)):
        raise UserError(f"{run}: no positive rupture rate to follow (wetshear grounds)")
    t_mid = np.array([0.5 * (r["t_s"][0] + r["t_s"][1]) for r in q], float)
    return {"t": dem.scales.time_to_nd(t_mid).tolist(), "nu_rel": (nu / nu[0]).tolist(), "source": str(gf)}


#: need name -> function(run, dem, z_cells) -> value
MEASURES = {"n_rows": lambda run, dem, z: depth_profile(run, dem, z)["n_rows"], "nu_of_t": rupture_rate}


def law_data(law: str, run: Path | None, dem, z_cells: np.ndarray) -> dict | None:
    """The data ``law`` needs, measured from ``run`` (None when it needs none)."""
    needs = laws.get(law).needs
    if not needs:
        return None
    if run is None:
        raise UserError(f"law {law}: needs {', '.join(needs)}, measured from a run folder (give RUN, not a fields file)")
    return {k: MEASURES[k](Path(run), dem, z_cells) for k in needs}
