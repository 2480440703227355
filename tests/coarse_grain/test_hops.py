# SPDX-License-Identifier: GPL-2.0-or-later
"""Hop statistics and self-diffusion recover the diffusivity of synthetic random walks."""
import sys
from pathlib import Path

import numpy as np
import pytest

from coarse_grain.dump_reader import expand_glob
from coarse_grain.hops import Frame, hop_statistics, read_frames, self_diffusion

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from hops_synth import D_P, DT_STEP, simulate  # noqa: E402


def test_hops_recover_the_parcels_diffusivity(tmp_path):
    truth = simulate(tmp_path, steps=60, n_parcels=10000, seed=0)
    frames = read_frames(expand_glob(str(tmp_path / "atoms.*.txt")), expand_glob(str(tmp_path / "bridges.*.txt")),
                         dt=DT_STEP, length=D_P)
    assert len(frames) == 61 and frames[1].t - frames[0].t == pytest.approx(0.01)
    band = lambda x, z: np.abs(x) < 3.25                       # noqa: E731  (the parcels' band)
    gdot = lambda x, z: np.full(np.shape(x), truth["gdot"])    # noqa: E731
    hs = hop_statistics(frames, band, gdot)
    est, err = hs.estimate(), hs.bootstrap()
    # the rule-based receivers are the walk's: C_hop = nu <dx^2> / 2 is the parcels' diffusivity
    # per unit strain over one interval, within the bootstrap error (measured: ratio 0.994-1.006)
    assert abs(est["C_hop"] - truth["D_step"]) < 3 * err["C_hop_err"]
    assert 0 < err["C_hop_err"] < 0.1 * est["C_hop"]
    # nu: 10 % of the contacts break per interval of strain 0.02, nearly all wet -> ~ 5 per unit strain
    assert 3.5 < est["nu"] < 5.5 and est["film_fraction"] < 0.01
    # successive hops on the lattice are slightly anti-correlated: the long-time MSD is ~5 % slower
    assert 0.85 * est["C_hop"] < truth["D_long"] < 1.02 * est["C_hop"]


def _walk_frames(n=400, steps=60, D=2.0e-3, dt=0.01, seed=0):
    """Particles doing Gaussian random walks in x (diffusivity D, length units^2/s), no bridges."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-5, 5, n)
    z = rng.uniform(1, 5, n)
    ids = np.arange(1, n + 1)
    e = np.zeros(0, np.int64)
    frames = []
    for k in range(steps + 1):
        frames.append(Frame(step=k, t=k * dt, ids=ids, type=np.ones(n, np.int64), x=x.copy(), z=z,
                            centre_liquid=np.zeros(n),
                            bi=e, bj=e, bx=np.zeros(0), bz=np.zeros(0), vb=np.zeros(0)))
        x = x + np.sqrt(2 * D * dt) * rng.standard_normal(n)
    return frames


def test_self_diffusion_recovers_a_random_walk():
    D, g = 2.0e-3, 0.5
    res = self_diffusion(_walk_frames(D=D), lambda x, z: np.abs(x) < 5, lambda x, z: np.full(np.shape(x), g))
    assert res["n_particles"] == 400
    assert abs(res["C_self"] - D / g) < 3 * res["C_self_err"] + 0.02 * D / g
    assert 0 < res["C_self_err"] < 0.15 * D / g
    assert res["strain"] == pytest.approx(g * 0.6)
