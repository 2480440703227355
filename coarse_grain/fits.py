# SPDX-License-Identifier: GPL-2.0-or-later
"""Shear-band fits: v_y(x) at each height by an error function -> W(z), then
W(z) = W_top [1 - (1 - z/H)^2]^alpha (docs/model.md eq. (2.1)), both with uncertainties, and the
fitted shear rate gdot(x, z) on the grid for the continuum solver.

Profile at one height:  v_y(x) = v0 + (U/2) erf((x - x_c)/W),
so dv_y/dx = U / (sqrt(pi) W) exp(-((x - x_c)/W)^2)   (the "erf-consistent" gdot of
docs/model.md eq. (2.2); the "paper" convention has prefactor sqrt(2/pi) instead of 1/sqrt(pi)).

Robust least squares: a soft-L1 fit (scale: the MAD of the residuals of a first plain fit)
flags outliers (|r| > 4 robust sigma); the final plain least-squares fit on the inliers
gives the parameters and the covariance s^2 (J^T J)^-1, s^2 = sum r^2 / (n - p).  Coarse-grained profiles are smooth on the kernel scale, so neighbouring grid
values are not independent: the covariance is multiplied by corr_length / dx (number of
grid points per independent value; 2 sqrt(pi) w for a Gaussian kernel of std w acting
on white noise), when corr_length > dx.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.special import erf

from continuum.profiles import band_width, shear_rate


@dataclass
class ErfFit:
    """Fit of one profile: parameters (v0, U, x_c, W) and their 1-sigma errors."""

    ok: bool
    v0: float = math.nan
    U: float = math.nan
    xc: float = math.nan
    W: float = math.nan
    v0_err: float = math.nan
    U_err: float = math.nan
    xc_err: float = math.nan
    W_err: float = math.nan
    rms: float = math.nan
    n: int = 0
    reason: str = ""


def erf_profile(x, v0, U, xc, W):
    """v0 + (U/2) erf((x - x_c)/W)."""
    return v0 + 0.5 * U * erf((np.asarray(x) - xc) / W)


def _robust_sigma(r: np.ndarray) -> float:
    return float(1.4826 * np.median(np.abs(r - np.median(r))))


def _covariance(res, n_par: int, corr: float) -> np.ndarray:
    """s^2 (J^T J)^-1, s^2 = sum(r^2) / (n - p), times the correlation factor corr (>= 1)."""
    J = res.jac
    dof = max(J.shape[0] - n_par, 1)
    s2 = float(np.sum(res.fun ** 2) / dof)
    try:
        cov = np.linalg.inv(J.T @ J) * s2
    except np.linalg.LinAlgError:
        return np.full((n_par, n_par), np.nan)
    return cov * max(corr, 1.0)


def fit_erf_profile(x: np.ndarray, v: np.ndarray, corr_length: float = 0.0, W_guess: float | None = None,
                    xc_guess: float | None = None, min_points: int = 8) -> ErfFit:
    """Robust (soft-L1) least-squares erf fit of v(x); NaNs are ignored.

    corr_length: correlation length of the data (same unit as x); 0 -> independent points.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    ok = np.isfinite(v)
    x, v = x[ok], v[ok]
    if x.size < min_points:
        return ErfFit(False, n=int(x.size), reason=f"only {x.size} finite points")
    span = float(x.max() - x.min())
    dx = span / max(x.size - 1, 1)
    xc0 = float(np.mean(x)) if xc_guess is None else xc_guess
    left, right = v[x < xc0], v[x >= xc0]
    U0 = (np.mean(right) - np.mean(left)) if left.size and right.size else float(np.ptp(v))
    if U0 == 0:
        return ErfFit(False, n=int(x.size), reason="flat profile")
    p0 = [float(np.mean(v)), float(U0), xc0, W_guess or span / 10]
    lo = [-np.inf, -np.inf, float(x.min()), dx * 0.05]
    hi = [np.inf, np.inf, float(x.max()), 2.0 * span]
    p0[3] = float(np.clip(p0[3], lo[3] * 1.01, hi[3] * 0.99))
    fun = lambda p: erf_profile(x, *p) - v  # noqa: E731
    try:
        first = least_squares(fun, p0, bounds=(lo, hi), x_scale="jac")
        scale = _robust_sigma(first.fun) or float(np.std(first.fun)) or 1e-300
        robust = least_squares(fun, first.x, bounds=(lo, hi), loss="soft_l1", f_scale=scale, x_scale="jac")
        # final plain least squares on the inliers (|r| < 4 robust sigma): honest covariance
        sigma = _robust_sigma(robust.fun) or scale
        inl = np.abs(robust.fun - np.median(robust.fun)) < 4.0 * sigma
        if inl.sum() < min_points:
            inl = np.ones_like(inl)
        xi, vi = x[inl], v[inl]
        res = least_squares(lambda p: erf_profile(xi, *p) - vi, robust.x, bounds=(lo, hi), x_scale="jac")
    except ValueError as exc:
        return ErfFit(False, n=int(x.size), reason=str(exc))
    cov = _covariance(res, 4, corr_length / dx if dx > 0 else 1.0)
    err = np.sqrt(np.abs(np.diag(cov)))
    p = res.x
    good = bool(res.success and np.all(np.isfinite(err)))
    return ErfFit(good, *map(float, p), *map(float, err), rms=float(np.sqrt(np.mean(res.fun ** 2))),
                  n=int(inl.sum()), reason="" if good else (res.message or "no convergence"))


def band_width_model(z, W_top, H, alpha):
    """docs/model.md eq. (2.1) as fitted: continuum.profiles.band_width without a floor (0 where the
    bracket is <= 0)."""
    return band_width(z, W_top, H, alpha, W_min=0.0)


#: a fitted filling height H above this many times the highest fitted height is not a band that
#: narrows towards the bottom (docs/model.md eq. (2.1)) but a constant width the fit cannot pin
H_MAX_FACTOR = 10.0


@dataclass
class BandFit:
    """(W_top, H, alpha) of (2.1) with 1-sigma errors; z measured from z0."""

    ok: bool
    W_top: float = math.nan
    H: float = math.nan
    alpha: float = math.nan
    W_top_err: float = math.nan
    H_err: float = math.nan
    alpha_err: float = math.nan
    chi2_red: float = math.nan
    reason: str = ""


def fit_band_width(z: np.ndarray, W: np.ndarray, W_err: np.ndarray, H_guess: float | None = None,
                   corr_length: float = 0.0) -> BandFit:
    """Weighted least-squares fit of (2.1) to W(z) (alpha bounded to (0, 2)).

    Errors: the covariance, scaled by the reduced chi^2 when it exceeds 1 and by
    corr_length / dz when the heights are closer than their correlation length.
    """
    z = np.asarray(z, dtype=float)
    W = np.asarray(W, dtype=float)
    sig = np.asarray(W_err, dtype=float)
    ok = np.isfinite(W) & np.isfinite(sig) & (sig > 0) & (z > 0)
    z, W, sig = z[ok], W[ok], sig[ok]
    if z.size < 4:
        return BandFit(False, reason=f"only {z.size} heights with a W fit")
    H0 = H_guess or float(z.max())
    p0 = [float(W.max()), H0, 0.5]
    lo, hi = [0.0, 1e-12, 1e-3], [np.inf, np.inf, 2.0]
    fun = lambda p: (band_width_model(z, *p) - W) / sig  # noqa: E731
    try:
        res = least_squares(fun, p0, bounds=(lo, hi), x_scale="jac")
    except ValueError as exc:
        return BandFit(False, reason=str(exc))
    dof = max(z.size - 3, 1)
    chi2 = float(np.sum(res.fun ** 2) / dof)
    try:
        dz = float(np.median(np.diff(np.sort(z)))) if z.size > 1 else 0.0
        corr = corr_length / dz if dz > 0 else 1.0
        cov = np.linalg.inv(res.jac.T @ res.jac) * max(chi2, 1.0) * max(corr, 1.0)
        err = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        err = np.full(3, np.nan)
    good = bool(res.success and np.all(np.isfinite(err)))
    reason = "" if good else (res.message or "singular")
    if good:   # converged is not determined: a parameter must be known better than itself
        W_top, H, alpha = map(float, res.x)
        if not (err[0] < W_top and err[1] < H and err[2] < max(alpha, 0.1)):
            good, reason = False, (f"the parameters are not determined (W_top = {W_top:.3g} +- {err[0]:.2g}, "
                                   f"H = {H:.3g} +- {err[1]:.2g}, alpha = {alpha:.3g} +- {err[2]:.2g})")
        elif H > H_MAX_FACTOR * float(z.max()):
            good, reason = False, (f"H = {H:.3g} is more than {H_MAX_FACTOR:g} x the highest fitted height "
                                   f"{float(z.max()):.3g}: the band does not narrow towards the bottom")
    return BandFit(good, *map(float, res.x), *map(float, err), chi2_red=chi2, reason=reason)


@dataclass
class ShearBandFit:
    """All fits of one CG file; lengths in the dump's unit, z measured from z0."""

    z: list
    W: list
    W_err: list
    U: list
    xc: list
    rows: list  # grid row index of each fitted height
    band: BandFit
    z0: float
    kernel_width: float
    deconvolved: bool
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        band = asdict(self.band)
        out = {"W": self.W, "z": self.z, "W_err": self.W_err, "U": self.U, "xc": self.xc,
               "W_top": band["W_top"], "H": band["H"], "alpha": band["alpha"],
               "W_top_err": band["W_top_err"], "H_err": band["H_err"], "alpha_err": band["alpha_err"],
               "band_fit_ok": band["ok"], "band_fit_note": band["reason"] or "ok", "chi2_red": band["chi2_red"],
               "z0": self.z0,
               "kernel_width": self.kernel_width, "deconvolved": self.deconvolved,
               "length_unit": "m (the dump's length unit)"}
        out.update(self.extra)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}


def mean_velocity(cg, t_min: float | None = None, t_max: float | None = None) -> np.ndarray:
    """Mass-weighted time mean v_y (nz, nx) = sum p_y / sum rho over the windows in [t_min, t_max]."""
    sel = np.ones(cg.t.shape, dtype=bool)
    if t_min is not None:
        sel &= cg.t >= t_min
    if t_max is not None:
        sel &= cg.t <= t_max
    if not sel.any():
        raise ValueError(f"no window with t in [t-min, t-max] = [{t_min}, {t_max}] (t from {cg.t.min()} to "
                         f"{cg.t.max()})")
    rho = cg.fields["rho"][sel].sum(axis=0)
    py = cg.fields["py"][sel].sum(axis=0)
    vy = np.full_like(rho, np.nan)
    dense = rho > 1e-6 * max(float(rho.max()), 0.0)
    np.divide(py, rho, out=vy, where=dense & (rho > 0))
    return vy


def fit_shear_band(cg, t_min: float | None = None, t_max: float | None = None, z0: float | None = None,
                   bed_fraction: float = 0.5, deconvolve: bool = False,
                   z_min: float | None = None) -> ShearBandFit:
    """erf fit of the time-mean v_y(x) at every height inside the bed (max solid fraction of
    the row >= bed_fraction x the overall max), then the (2.1) fit of W(z) over the heights
    z - z0 > z_min (default: one kernel width; below it the measured W is the kernel's
    own width sqrt(2) w, not the band's, and (2.1) cannot follow it).

    deconvolve: report sqrt(W^2 - 2 w^2), the width before smoothing by the kernel of std w
    (exact for a uniform density; rows with W^2 <= 2 w^2 are dropped).
    """
    vy = mean_velocity(cg, t_min, t_max)
    sel = np.ones(cg.t.shape, dtype=bool)
    if t_min is not None:
        sel &= cg.t >= t_min
    if t_max is not None:
        sel &= cg.t <= t_max
    phi = cg.fields["solid_fraction"][sel].mean(axis=0)
    w = float(cg.attrs["kernel_width"])
    z0 = float(cg.attrs["z_lo"]) if z0 is None else z0
    row_max = phi.max(axis=1)
    bed = row_max >= bed_fraction * row_max.max() if row_max.max() > 0 else np.zeros(phi.shape[0], bool)
    corr = 2.0 * math.sqrt(math.pi) * w
    zs, Ws, Werr, Us, xcs, rows = [], [], [], [], [], []
    x_mid = float(cg.attrs.get("x_mid", np.mean(cg.x)))
    for iz in np.flatnonzero(bed):
        if cg.attrs.get("half"):
            # half cell: v_y antisymmetric about x_mid, fit the odd extension
            x = np.concatenate([2 * x_mid - cg.x[::-1], cg.x])
            v = np.concatenate([-vy[iz, ::-1], vy[iz]])
        else:
            x, v = cg.x, vy[iz]
        f = fit_erf_profile(x, v, corr_length=corr, W_guess=max(2 * w, 4 * cg.dx), xc_guess=x_mid)
        if not f.ok or f.W_err > f.W:
            continue
        Wv, We = f.W, f.W_err
        if deconvolve:
            if Wv ** 2 <= 2 * w ** 2:
                continue
            Wd = math.sqrt(Wv ** 2 - 2 * w ** 2)
            We, Wv = We * Wv / Wd, Wd
        zs.append(float(cg.z[iz] - z0))
        Ws.append(Wv)
        Werr.append(We)
        Us.append(f.U)
        xcs.append(f.xc)
        rows.append(int(iz))
    if not zs:
        warnings.warn("no height with a successful erf fit", stacklevel=2)
    z_min = w if z_min is None else z_min
    za = np.array(zs)
    use = za > z_min
    band = fit_band_width(za[use], np.array(Ws)[use], np.array(Werr)[use], corr_length=corr)
    return ShearBandFit(zs, Ws, Werr, Us, xcs, rows, band, z0, w, deconvolve,
                        extra={"band_fit_z_min": z_min, "band_fit_heights": int(use.sum())})


def fitted_shear_rate(x: np.ndarray, z: np.ndarray, fit: ShearBandFit, V: float | None = None,
                      convention: str = "erf", W_floor: float = 0.0, use_model: bool = True) -> np.ndarray:
    """gdot(x, z) on the grid (len(z), len(x)) from a ShearBandFit, in 1/(time unit of v).

    z measured from fit.z0.  use_model: W(z) from the (2.1) fit (else interpolated per-height
    fits); W_floor: lower bound of W (docs/model.md eq. (2.1): the paper implies W >= 1.5 d_p); V: velocity
    difference of the two halves (default: mean fitted U); convention "erf" (dv/dx of the erf
    profile) or "paper" (sqrt(2/pi) V/W exp(-(x/W)^2), docs/model.md eq. (2.2)); x_c from the mean
    fitted centre.
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if convention not in ("erf", "paper"):
        raise ValueError(f"convention must be 'erf' or 'paper', got {convention!r}")
    if use_model:
        if not fit.band.ok:
            raise ValueError(f"the W(z) fit failed ({fit.band.reason}): use use_model=False")
        W = band_width_model(z, fit.band.W_top, fit.band.H, fit.band.alpha)
    else:
        if not fit.z:
            raise ValueError("no per-height W fit")
        W = np.interp(z, fit.z, fit.W)
    W = np.maximum(W, max(W_floor, 1e-300))
    U = float(np.mean(np.abs(fit.U))) if V is None else V
    xc = float(np.mean(fit.xc)) if fit.xc else 0.0
    return shear_rate(x[None, :] - xc, W[:, None], V=U, convention=convention)


def shear_rate_record(cg, fit: ShearBandFit, convention: str = "erf"):
    """(z rows >= 0 above z0, gdot (nz_rows, nx) in 1/s, attributes) of ``fit`` on the grid of the
    fields ``cg``: W(z) of the (2.1) fit, or the measured per-height W where (2.1) is not
    determined (attribute W_source says which)."""
    z = np.asarray(cg.z, float) - fit.z0
    rows = z >= 0
    source = "(2.1) fit" if fit.band.ok else f"measured W(z) (the (2.1) fit is not determined: {fit.band.reason})"
    gdot = fitted_shear_rate(cg.x, z[rows], fit, convention=convention, use_model=fit.band.ok)
    attrs = {"convention": convention, "W_source": source, "W_top": fit.band.W_top, "H": fit.band.H,
             "alpha": fit.band.alpha, "z0": fit.z0, "U": float(np.mean(np.abs(fit.U))), "xc": float(np.mean(fit.xc))}
    return z[rows], gdot, attrs
