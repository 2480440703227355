# SPDX-License-Identifier: GPL-2.0-or-later
"""The fields in motion: an animation of Q/Q0(x, z, t), DEM (cg/fields.h5) beside the calibrated
continuum (continuum/calibrated.h5, regridded onto the DEM's CG grid), one frame per CG window,
with the peak positions x_c (docs/model.md eq. (4.1)) of both at the comparison heights, so the migration of
the liquid peak away from the band can be watched.

Written as a GIF (Pillow, workflow/report/movie.py; embedded in the report) and, when an ffmpeg is at
hand (on PATH or imageio-ffmpeg's, `make viz`), also as an MP4 beside it.  Non-dimensional units
(docs/model.md §2): x, z in d_p, t in 1/gdot_c.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from workflow.report.movie import ffmpeg_exe, write_gif, write_mp4

GIF_DPI = 72                         # 11 in x 3.3 in figure: 792 x 238 px
FPS = 4


def _frames(dem, Qc_dem, cmp):
    """The figure and its per-frame update function (frame k = CG window k)."""
    import matplotlib.pyplot as plt

    qd, qc = dem.Q / dem.Q0, np.asarray(Qc_dem) / dem.Q0
    # fixed over the frames; the top of the range keeps the peak's structure (not saturated)
    lo, hi = np.percentile(np.concatenate([qd.ravel(), qc.ravel()]), [0.5, 99.9])
    ext = [0, float(dem.x[-1]), float(dem.z[0]), float(dem.z[-1])]
    t_s = np.asarray(dem.t_si, float) - float(dem.t_si[0])
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.3), sharey=True, layout="constrained")
    ims, marks = [], []
    heights = list(cmp["per_height"].values())
    for a, f, name, key in ((ax[0], qd, "DEM", "x_c_dem"), (ax[1], qc, "calibrated continuum", "x_c_cont")):
        ims.append(a.imshow(f[0], origin="lower", extent=ext, aspect="auto", vmin=lo, vmax=hi, cmap="viridis"))
        a.set_title(name)
        a.set_xlabel("x / d_p (distance from the slit)")
        for ph in heights:                         # the comparison heights
            a.axhline(ph["z"], color="w", lw=0.6, ls=":")
        (m,) = a.plot([], [], "o", ms=7, mfc="none", mec="r", mew=1.8, label=f"x_c of the {name}")
        marks.append((m, key))
    (m,) = ax[1].plot([], [], "x", ms=7, color="w", mew=1.5, label="x_c of the DEM")
    marks.append((m, "x_c_dem"))
    ax[0].set_ylabel("z / d_p")
    for a in ax:
        a.legend(loc="upper right", fontsize=7, framealpha=0.7)
    fig.colorbar(ims[0], ax=ax, shrink=0.9, label="Q / Q0")
    sup = fig.suptitle("")

    def update(k: int):
        for im, f in zip(ims, (qd, qc)):
            im.set_data(f[k])
        for m, key in marks:
            xs = np.array([ph[key][k] for ph in heights], float)
            zs = np.array([ph["z"] for ph in heights], float)
            ok = np.isfinite(xs)
            m.set_data(xs[ok], zs[ok])
        sup.set_text(f"Q/Q0(x, z): CG window {k + 1}/{len(t_s)}, t = {dem.t[k]:.2f} "
                     f"({t_s[k]:.1f} s of shear)")
        return [*ims, *(m for m, _ in marks), sup]

    return fig, update, len(t_s)


def fields_frames(dem, Qc_dem, cmp, dpi: int = GIF_DPI) -> list[np.ndarray]:
    """The animation's frames as (h, w, 3) uint8 images, one per CG window."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, update, n = _frames(dem, Qc_dem, cmp)
    fig.set_dpi(dpi)
    frames = []
    try:
        for k in range(n):
            update(k)
            fig.canvas.draw()
            if k == 0:                          # the layout of frame 0 holds for all: freeze it
                fig.set_layout_engine("none")
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    finally:
        plt.close(fig)
    return frames


def write_fields_animation(dem, Qc_dem, cmp, out: Path, fps: float = FPS) -> tuple[Path, Path | None]:
    """Write the GIF ``out`` (one frame per CG window of ``dem``) and, with an ffmpeg, the MP4
    ``out`` with suffix .mp4.  ``dem``: workflow.analysis.inputs.DemData; ``Qc_dem``: the
    continuum's Q on the DEM grid (nt, nz, nx); ``cmp``: compare_fields' result.
    Returns (gif, mp4 or None)."""
    out = Path(out)
    frames = fields_frames(dem, Qc_dem, cmp)
    write_gif(frames, out, fps)
    mp4 = None
    if ffmpeg_exe():
        mp4 = write_mp4(frames, out.with_suffix(".mp4"), fps)
    return out, mp4
