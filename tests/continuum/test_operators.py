# SPDX-License-Identifier: GPL-2.0-or-later
"""Beyond-the-paper operators (continuum.operators): conservative, reduce to the baseline, and
move liquid the right way."""
import numpy as np
import pytest

from continuum.grid import operator_2d
from continuum.operators import depth_operator, gravity_operator, integrate


@pytest.fixture
def gdot():
    rng = np.random.default_rng(3)
    return 0.5 + rng.random((6, 9))


def test_depth_operator_reduces_to_baseline(gdot):
    A = depth_operator(gdot, np.ones(6), 0.3, 0.2)
    B = operator_2d(gdot, 1.0, 0.3, 0.2)
    assert abs(A - B).max() < 1e-12


def test_operators_conserve_mass(gdot):
    c = np.linspace(0.5, 2.0, 6)
    for M in (depth_operator(gdot, c, 0.3, 0.2), gravity_operator(6, 9, 0.3, 0.7)):
        assert np.abs(np.asarray(M.sum(axis=0))).max() < 1e-12      # column sums zero -> mass exact
    q0 = np.full((6, 9), 0.01)
    Q, _ = integrate(depth_operator(gdot, c, 0.3, 0.2) + gravity_operator(6, 9, 0.3, 0.7), q0,
                      np.array([0.0, 0.5, 2.0]))
    assert np.allclose(Q.sum(axis=(1, 2)), q0.sum(), rtol=1e-12)
    assert Q.min() >= -1e-15


def test_gravity_moves_liquid_down():
    nz, nx = 8, 3
    Q, _ = integrate(gravity_operator(nz, nx, 0.5, 1.0), np.full((nz, nx), 1.0), np.array([0.0, 1.0, 50.0]))
    prof = Q[1].mean(axis=1)
    assert prof[0] > 1 > prof[-1]                       # bottom wetter, top drier
    assert np.all(np.diff(prof) <= 1e-12)               # monotone in z
    assert Q[2, 0].mean() > 0.99 * nz                   # eventually all at the bottom row
    # no diffusion: a uniform C(z) times a uniform gdot leaves a uniform state unchanged
    Qc, _ = integrate(depth_operator(np.ones((nz, nx)), np.linspace(1, 3, nz), 0.5, 0.5),
                       np.full((nz, nx), 1.0), np.array([0.0, 1.0]))
    assert np.allclose(Qc[1], 1.0)
