# SPDX-License-Identifier: GPL-2.0-or-later
"""Sobol' indices against the Ishigami function's known values (a = 7, b = 0.1)."""
import numpy as np

from workflow.closure.sobol import sobol_indices


def ishigami(u):
    x = -np.pi + 2 * np.pi * u
    return np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_ishigami_indices():
    r = sobol_indices(ishigami, 3, n=2**14)
    # analytic: S1 = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437
    assert np.allclose(r["S1"], [0.3139, 0.4424, 0.0], atol=0.02)
    assert np.allclose(r["ST"], [0.5576, 0.4424, 0.2437], atol=0.02)


def test_additive_function_has_no_interactions():
    r = sobol_indices(lambda u: 2 * u[:, 0] + u[:, 1], 3, n=2**12)
    assert np.allclose(r["S1"], [0.8, 0.2, 0.0], atol=0.01)
    assert np.allclose(r["ST"], r["S1"], atol=0.01)
