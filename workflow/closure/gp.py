# SPDX-License-Identifier: GPL-2.0-or-later
"""Gaussian-process regression of one score over the design's unit box (scikit-learn).

Each seed's run is one observation (the rows of a point share its coordinates), so the white
noise the kernel learns is the seed-to-seed scatter of the score: kernel = C * RBF (one length
per key, automatic relevance) + White; y normalised.  A log score (C_liq) is regressed in ln.

Leave-one-out removes a point with all its seeds, refits the hyperparameters, and predicts the
point's seed mean; the check counts the points whose seed mean lies within 2 seed sigma of the
prediction (seed sigma: the pooled standard deviation of one run about its point's mean).
"""
from __future__ import annotations

import math

import numpy as np

RESTARTS = 4
SEED = 0


def kernel(dim: int):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    return (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(length_scale=np.ones(dim), length_scale_bounds=(0.05, 100.0))
            + WhiteKernel(0.1, (1e-6, 10.0)))


def fit(X: np.ndarray, y: np.ndarray, theta=None):
    """The fitted regressor (``theta``: the kernel's log hyperparameters, not optimised again)."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor

    k = kernel(X.shape[1])
    if theta is not None:
        k = k.clone_with_theta(np.asarray(theta, float))
    gp = GaussianProcessRegressor(kernel=k, normalize_y=True, n_restarts_optimizer=0 if theta is not None else RESTARTS,
                                  optimizer=None if theta is not None else "fmin_l_bfgs_b", random_state=SEED)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(X, y)
    return gp


def pooled_seed_sigma(y: np.ndarray, idx: np.ndarray) -> float:
    """Pooled standard deviation of one run about its point's mean (points with >= 2 seeds)."""
    ss, dof = 0.0, 0
    for i in np.unique(idx):
        v = y[idx == i]
        if v.size >= 2:
            ss += float(np.sum((v - v.mean()) ** 2))
            dof += v.size - 1
    return math.sqrt(ss / dof) if dof else float("nan")


def within_2_sigma(error: float, sigma: float) -> bool | None:
    """|error| <= 2 sigma; None when the seed sigma is unknown (no point with two seeds)."""
    if not math.isfinite(sigma):
        return None
    return bool(abs(error) <= 2 * sigma)


def latent_sd(gp, X) -> np.ndarray:
    """Predictive standard deviation of the mean function (the white seed noise taken out)."""
    _, sd = gp.predict(X, return_std=True)
    white = float(np.exp(gp.kernel_.theta[-1])) * float(gp._y_train_std) ** 2 if hasattr(gp, "_y_train_std") else 0.0
    return np.sqrt(np.maximum(sd ** 2 - white, 0.0))


def leave_one_out(X: np.ndarray, y: np.ndarray, idx: np.ndarray, sigma: float) -> dict:
    """Per point: the seed mean, the prediction without the point, its sd, and whether within 2 sigma."""
    rows = []
    for i in np.unique(idx):
        keep = idx != i
        if len(np.unique(idx[keep])) < 3:
            continue
        gp = fit(X[keep], y[keep])
        xi = X[idx == i][:1]
        mean = float(np.mean(y[idx == i]))
        pred = float(gp.predict(xi)[0])
        sd = float(latent_sd(gp, xi)[0])
        rows.append({"point": int(i), "observed": mean, "predicted": pred, "predicted_sd": sd,
                     "error": pred - mean, "within_2_seed_sigma": within_2_sigma(pred - mean, sigma)})
    within = [r["within_2_seed_sigma"] for r in rows if r["within_2_seed_sigma"] is not None]
    return {"points": rows, "fraction_within_2_seed_sigma": float(np.mean(within)) if within else None,
            "rms_error": float(np.sqrt(np.mean([r["error"] ** 2 for r in rows]))) if rows else None}
