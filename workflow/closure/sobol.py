# SPDX-License-Identifier: GPL-2.0-or-later
"""First-order and total Sobol' indices of a function on the unit box (pick-freeze estimators:
Saltelli et al. 2010 for S_i, Jansen 1999 for S_Ti), from scipy.stats.qmc Sobol' points."""
from __future__ import annotations

from collections.abc import Callable

import numpy as np


def sobol_indices(f: Callable[[np.ndarray], np.ndarray], dim: int, n: int = 4096, seed: int = 0) -> dict:
    """{"S1": [dim], "ST": [dim], "variance", "n"} of f: (m, dim) in [0, 1)^dim -> (m,).

    A, B: two independent halves of a scrambled Sobol' sequence of 2 dim columns; AB_i = A with
    column i from B.  S_i = mean(f(B) (f(AB_i) - f(A))) / V, S_Ti = mean((f(A) - f(AB_i))^2) / (2 V)."""
    from scipy.stats import qmc

    m = int(2 ** np.ceil(np.log2(max(n, 2))))
    base = qmc.Sobol(d=2 * dim, scramble=True, seed=seed).random(m)
    A, B = base[:, :dim], base[:, dim:]
    fA, fB = np.asarray(f(A), float), np.asarray(f(B), float)
    V = float(np.var(np.concatenate([fA, fB]), ddof=1))
    S1, ST = [], []
    for i in range(dim):
        ABi = A.copy()
        ABi[:, i] = B[:, i]
        fAB = np.asarray(f(ABi), float)
        S1.append(float(np.mean(fB * (fAB - fA)) / V) if V > 0 else 0.0)
        ST.append(float(0.5 * np.mean((fA - fAB) ** 2) / V) if V > 0 else 0.0)
    return {"S1": S1, "ST": ST, "variance": V, "n": m}
