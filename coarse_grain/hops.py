# SPDX-License-Identifier: GPL-2.0-or-later
"""Liquid hops and particle self-diffusion from a dense series of dumps (no continuum model).

The liquid-migration contact model (docs/model.md §3.3) moves liquid only when a bridge ruptures:
half of its volume goes to each particle p of the pair and is shared equally by p's other wet
bridges (to p's film when it has none).  Seen in snapshots a short interval apart:

- a bridge wet (V_b > 0) in snapshot k and not wet in snapshot k+1 has ruptured (ruptured
  bridges leave the pair/gran/local dump);
- its volume V_b (at k) went, per side p, in equal parts to p's bridges that are wet at k+1
  (the receivers), or to p's film if it has none: the receiving points are the receivers'
  contact points at k+1 (the mid-point of the branch vector) or p's centre at k+1; the hop's
  displacement dx = (receiving point at k+1) - (contact point of the ruptured bridge at k);
- volume-weighted rupture rate per unit strain nu = sum(V_b of the ruptured bridges) /
  sum over the snapshots of (liquid volume x local shear rate x interval), the liquid being the
  wet bridges (at their contact points) and each particle's film plus wall-bridge liquid
  (film + share - half its pair bridges, at its centre);
- a tagged parcel of liquid then hops nu times per unit strain with mean squared displacement
  <dx^2>, so its diffusivity is D = nu <dx^2> / 2 per unit strain (C*_hop when lengths are in
  d_p and the shear rate is the one the continuum's gdot stands for).

Particles carry their films and bridges, so the liquid also moves with the particles'
self-diffusion: D_p = MSD_x(tau) / (2 tau) from the x positions (x is not periodic),
fitted over lags in a window of the series, C*_self = D_p / (gdot d_p^2).

Only rupture events and particles selected by the caller's ``band(x, z)`` are counted; the
caller also gives the local shear rate ``gdot(x, z)`` (1/s).  Lengths are in units of
``length`` (d_p for wetshear), x measured from ``x_mid``; times in s.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from coarse_grain.bridges import BridgeColumns, read_bridges
from coarse_grain.dump_reader import DumpFormatError, iter_snapshots


@dataclass
class Frame:
    """One snapshot: particles sorted by id and the wet pair bridges (contact mid-points)."""

    step: int
    t: float                  # s
    ids: np.ndarray           # (n,) sorted
    type: np.ndarray
    x: np.ndarray             # centres, relative to x_mid, in ``length`` units
    z: np.ndarray
    centre_liquid: np.ndarray  # film + wall-bridge liquid at the centre (volume)
    bi: np.ndarray            # wet bridges: particle ids
    bj: np.ndarray
    bx: np.ndarray            # contact (mid) point
    bz: np.ndarray
    vb: np.ndarray            # bridge volume


def read_frames(atoms_paths: Sequence[str], bridges_paths: Sequence[str], *, dt: float, length: float = 1.0,
                x_mid: float = 0.0, film_column: str = "f_liquidFilmVolume",
                share_column: str = "f_liquidBridgeShare",
                bridge_columns: BridgeColumns | None = None) -> list[Frame]:
    """The snapshots of matching atoms and bridges dumps (same timesteps, in order)."""
    cols = bridge_columns or BridgeColumns()
    frames = []
    bridges = iter_snapshots(list(bridges_paths))
    for a in iter_snapshots(list(atoms_paths)):
        b = next(bridges, None)
        if b is None or b.step != a.step:
            raise DumpFormatError(f"{a.where()}: no bridges snapshot at the same timestep "
                                  f"({'none left' if b is None else f'next is timestep {b.step}'})")
        ids = a.column("id").astype(np.int64)
        o = np.argsort(ids)
        film = a.column(film_column)[o] if a.has(film_column) else np.zeros(ids.size)
        centre = film.copy()
        br = read_bridges(b, cols)
        wet = br.volume > 0
        if a.has(share_column):              # share = half of each pair bridge + all wall bridges
            centre += a.column(share_column)[o]
            for end in (br.id_i[wet], br.id_j[wet]):
                pos = np.searchsorted(ids[o], end)
                ok = (pos < ids.size) & (ids[o][np.minimum(pos, ids.size - 1)] == end)
                np.add.at(centre, pos[ok], -0.5 * br.volume[wet][ok])
        mid = 0.5 * (br.pos_i[wet] + br.pos_j[wet])
        frames.append(Frame(step=a.step, t=a.step * dt, ids=ids[o], type=a.column("type")[o].astype(np.int64),
                            x=(a.column("x")[o] - x_mid) / length, z=a.column("z")[o] / length,
                            centre_liquid=np.maximum(centre, 0.0), bi=br.id_i[wet], bj=br.id_j[wet],
                            bx=(mid[:, 0] - x_mid) / length, bz=mid[:, 2] / length, vb=br.volume[wet].copy()))
    if len(frames) < 2:
        raise DumpFormatError(f"{atoms_paths[0] if atoms_paths else 'no files'}: need at least two snapshots "
                              f"for hop statistics, got {len(frames)}")
    return frames


def _keys(i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Order-independent integer key of a pair of particle ids."""
    lo, hi = np.minimum(i, j).astype(np.int64), np.maximum(i, j).astype(np.int64)
    return lo * np.int64(2 ** 31) + hi


@dataclass
class HopStats:
    """Per interval k -> k+1: ruptured volume, exposure sum(V gdot dt), the volume-weighted sums
    of dx^2 and of the hop weights (all of V_b), the part to films, and the event count."""

    ruptured: np.ndarray
    exposure: np.ndarray
    dx2_sum: np.ndarray
    weight: np.ndarray
    film: np.ndarray
    events: np.ndarray

    def estimate(self, idx=None) -> dict:
        """nu (per unit strain), <dx^2>, film fraction and C_hop = nu <dx^2> / 2 over the
        intervals ``idx`` (all by default; repeated indices count repeatedly)."""
        s = slice(None) if idx is None else idx
        R, E, S, W, F = (np.sum(a[s]) for a in (self.ruptured, self.exposure, self.dx2_sum, self.weight, self.film))
        nu = R / E if E > 0 else float("nan")
        dx2 = S / W if W > 0 else float("nan")
        return {"nu": float(nu), "dx2": float(dx2), "film_fraction": float(F / W) if W > 0 else float("nan"),
                "C_hop": float(nu * dx2 / 2)}

    def bootstrap(self, n: int = 400, seed: int = 0) -> dict:
        """Standard deviations of the estimates over resamples of the intervals."""
        rng = np.random.default_rng(seed)
        m = self.ruptured.size
        est = [self.estimate(rng.integers(0, m, m)) for _ in range(n)]
        return {k + "_err": float(np.nanstd([e[k] for e in est], ddof=1)) for k in ("nu", "dx2", "C_hop")}


def _ranges(lo: np.ndarray, cnt: np.ndarray) -> np.ndarray:
    """Concatenation of arange(lo[i], lo[i] + cnt[i])."""
    total = int(cnt.sum())
    start = np.repeat(lo, cnt)
    offs = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return start + offs


def hop_statistics(frames: Sequence[Frame], band: Callable, gdot: Callable) -> HopStats:
    """Rupture events of the bridges whose contact point at k is in ``band``, per interval."""
    out = {k: [] for k in ("ruptured", "exposure", "dx2_sum", "weight", "film", "events")}
    for f0, f1 in zip(frames[:-1], frames[1:]):
        dt = f1.t - f0.t
        if not dt > 0:
            raise ValueError(f"snapshots at timesteps {f0.step} and {f1.step} are not in increasing time")
        k0, k1 = _keys(f0.bi, f0.bj), _keys(f1.bi, f1.bj)
        inb = band(f0.bx, f0.bz)
        inp = band(f0.x, f0.z)
        exposure = dt * (float(np.sum(f0.vb[inb] * gdot(f0.bx[inb], f0.bz[inb])))
                         + float(np.sum(f0.centre_liquid[inp] * gdot(f0.x[inp], f0.z[inp]))))
        r = np.flatnonzero(~np.isin(k0, k1) & inb)
        side = np.concatenate([f0.bi[r], f0.bj[r]])
        xc = np.concatenate([f0.bx[r], f0.bx[r]])
        half = 0.5 * np.concatenate([f0.vb[r], f0.vb[r]])
        ends = np.concatenate([f1.bi, f1.bj])
        which = np.concatenate([np.arange(f1.bi.size)] * 2)
        o = np.argsort(ends, kind="stable")
        ends, which = ends[o], which[o]
        lo = np.searchsorted(ends, side, "left")
        cnt = np.searchsorted(ends, side, "right") - lo
        # sides with receivers: V_b/2 shared equally
        has = cnt > 0
        rec = which[_ranges(lo[has], cnt[has])]
        dx = f1.bx[rec] - np.repeat(xc[has], cnt[has])
        w = np.repeat(half[has] / cnt[has], cnt[has])
        # sides without: to the film, at the particle centre at k+1
        pf = side[~has]
        pos = np.minimum(np.searchsorted(f1.ids, pf), max(f1.ids.size - 1, 0))
        ok = f1.ids[pos] == pf if f1.ids.size else np.zeros(pf.size, bool)
        dxf = f1.x[pos[ok]] - xc[~has][ok]
        wf = half[~has][ok]
        out["ruptured"].append(float(f0.vb[r].sum()))
        out["exposure"].append(exposure)
        out["dx2_sum"].append(float(np.sum(w * dx * dx) + np.sum(wf * dxf * dxf)))
        out["weight"].append(float(w.sum() + wf.sum()))
        out["film"].append(float(wf.sum()))
        out["events"].append(int(r.size))
    return HopStats(**{k: np.asarray(v, float) for k, v in out.items()})


def self_diffusion(frames: Sequence[Frame], band: Callable, gdot: Callable, types=(1,),
                   fit_window=(0.25, 0.5), n_boot: int = 200, seed: int = 0) -> dict:
    """D_p from the x mean squared displacement of the particles of ``types`` that are in
    ``band`` in the first frame and present in every frame: MSD(tau) over every time origin,
    fitted MSD = a + 2 D tau over lags tau in ``fit_window`` x the series duration (past the
    caged short-time regime).  C_self = D / gdot with gdot the mean local shear rate of the
    particles at the start; error: bootstrap over particles."""
    f0 = frames[0]
    sel = np.isin(f0.type, np.asarray(types)) & band(f0.x, f0.z)
    ids = f0.ids[sel]
    X = np.empty((len(frames), ids.size))
    keep = np.ones(ids.size, bool)
    for k, f in enumerate(frames):
        pos = np.minimum(np.searchsorted(f.ids, ids), max(f.ids.size - 1, 0))
        keep &= f.ids[pos] == ids
        X[k] = f.x[pos]
    X = X[:, keep]
    t = np.array([f.t for f in frames])
    if X.shape[1] < 2:
        raise ValueError(f"self-diffusion: {X.shape[1]} particle(s) in the band")
    dt = float(np.median(np.diff(t)))
    lags = np.arange(1, len(frames))
    tau = lags * dt
    use = (tau >= fit_window[0] * (t[-1] - t[0])) & (tau <= fit_window[1] * (t[-1] - t[0]))
    if use.sum() < 2:
        use = lags <= max(2, lags.size // 2)
    lags, tau = lags[use], tau[use]
    g = gdot(f0.x[sel][keep], f0.z[sel][keep])

    def fit(cols):
        msd = np.array([np.mean((X[l:, cols] - X[:-l, cols]) ** 2) for l in lags])
        return np.polyfit(tau, msd, 1)[0] / 2, msd

    D, msd = fit(slice(None))
    gm = float(np.mean(g))
    rng = np.random.default_rng(seed)
    n = X.shape[1]
    boot = [fit(rng.integers(0, n, n))[0] / gm for _ in range(n_boot)]
    return {"D_p": float(D), "gdot": gm, "C_self": float(D / gm), "C_self_err": float(np.std(boot, ddof=1)),
            "n_particles": int(n), "fit_lags_s": [float(tau[0]), float(tau[-1])], "msd": msd.tolist(),
            "tau_s": tau.tolist(), "strain": float(gm * (t[-1] - t[0]))}
