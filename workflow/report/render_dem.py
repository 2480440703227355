# SPDX-License-Identifier: GPL-2.0-or-later
"""Pictures of the DEM: one snapshot of the wet shear cell (PNG) or the shear as a movie, rendered
headless with OVITO's Python module (optional extra ``viz``: `make viz` or `pip install .[viz]`)
and its Tachyon ray tracer.

What is drawn (docs/workflow.md, "Pictures"):
- free particles (type 1) coloured by v_y on a diverging map symmetric about 0, from -V/2 to +V/2
  (the wall speeds), in mm/s; drawn at ``PARTICLE_SCALE`` of their radius so that the bridges
  between them can be seen;
- glued wall particles greyed: type 2 (x < 0 half, v_y = -V/2) dark grey, type 3 (x > 0 half,
  v_y = +V/2) light grey, so the slit at x = 0 shows as the change of grey in the bottom plate;
- liquid bridges (the bridges dump: id_i, id_j, bridge volume V_b; V_b > 0 only) as bonds between
  the two particle centres, of width 2 r_b with r_b = (3 V_b / 4 pi)^(1/3) the radius of the
  sphere of the bridge's volume (a cylinder spanning the gap would be infinitely wide at
  contact), coloured by V_b in nL (1 nL = 1e-12 m^3), from 0 to the scene's maximum bridge volume;
- a camera in front of the cell (looking along +y, from above) that shows the slit, both L-walls
  and the shear band, and two colour bars with their units.

All lengths and velocities are the dump's (SI: m, m/s).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.atomic import atomic_path
from workflow.errors import UserError, user_errors
from workflow.records import RunRecord

HIDE_ENV = "WETSHEAR_NO_OVITO"       # set (non-empty) to behave as if OVITO were not installed
INSTALL_HINT = ("OVITO's Python module is not installed: run `make viz` "
                "(or `pip install .[viz]`; headless rendering also needs Debian's libvulkan1 "
                "and mesa-vulkan-drivers)")
PARTICLE_SCALE = 0.6                 # drawn radius / true radius
GREY_MINUS = (0.38, 0.38, 0.40)      # glued, x < 0 half (type 2)
GREY_PLUS = (0.72, 0.72, 0.74)       # glued, x > 0 half (type 3)
NL = 1e-12                           # m^3 per nL
RENDER_SIZE = (1600, 700)            # pixels of the Tachyon image (margins are cropped)
MOVIE_SIZE = (1200, 525)             # the same for each frame of a movie
COMPOSE_DPI = 130                    # the picture is WIDTH_IN wide: 1300 px
WIDTH_IN = 10.0                      # picture width (in)
IMAGE_ASPECT = 0.455                 # height / width of the rendering's area in the picture
EXTRA_IN = 1.55                      # title, colour bars and the grey-walls line below (in)
TILT_DEG = 30.0                      # camera elevation above the horizontal
FOV_DEG = 20.0                       # OVITO's perspective field of view
FRAME = 0.62                         # camera distance in bed widths / tan(fov)
VY_CMAP = "RdBu_r"                   # diverging, symmetric about v_y = 0
VB_CMAP = "viridis"


class OvitoMissing(UserError):
    """OVITO's Python module cannot be imported (or is hidden by $WETSHEAR_NO_OVITO)."""


def ovito_missing_reason() -> str | None:
    """None when OVITO can be used, else the one-line reason (with how to get it)."""
    if os.environ.get(HIDE_ENV):
        return f"{INSTALL_HINT} (hidden by ${HIDE_ENV})"
    try:
        import ovito  # noqa: F401
    except ImportError:
        return INSTALL_HINT
    return None


def require_ovito() -> None:
    reason = ovito_missing_reason()
    if reason:
        raise OvitoMissing(reason)


# ---- which dump ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Dump:
    """One main snapshot of a run: its timestep, time since shear start (s) and files."""

    step: int
    t_s: float
    atoms: Path
    bridges: Path | None      # None when the run has no bridges dump at this step


def run_info(run: Path) -> RunRecord:
    """The run.json record of ``run``."""
    return RunRecord.from_json(layout.run_json(run))


def main_dumps(run: Path, info: RunRecord | None = None) -> list[Dump]:
    """The main (not burst) dumps of ``run`` from the shear start on that exist on disk, in order."""
    info = info or run_info(run)
    steps = info.dump_steps
    times = info.dump_times_since_shear_start
    if not steps or not times or len(steps) != len(times):
        raise UserError(f"{layout.run_json(run)}: field 'dump_steps'/'dump_times_since_shear_start' "
                        f"missing or of different lengths")
    out = []
    for step, t in zip(steps, times):
        a = layout.dumps_dir(run) / f"atoms.{int(step)}.txt"
        b = layout.dumps_dir(run) / f"bridges.{int(step)}.txt"
        if a.exists():
            out.append(Dump(int(step), float(t), a, b if b.exists() else None))
    if not out:
        raise UserError(f"{layout.dumps_dir(run)}: no atoms.<step>.txt dump of the shear "
                        f"(steps {steps[0]}..{steps[-1]} in run.json)")
    return out


def nearest_dump(dumps: list[Dump], t_s: float | None) -> Dump:
    """The dump nearest to ``t_s`` seconds since shear start; the last one when None."""
    if t_s is None:
        return dumps[-1]
    if not math.isfinite(t_s):
        raise UserError(f"--time: must be a finite number of seconds, got {t_s}")
    return min(dumps, key=lambda d: abs(d.t_s - t_s))


def first_and_last(dumps: list[Dump]) -> tuple[Dump, Dump]:
    """The first dump after the shear started (at t = 0 the liquid is still all in the films and
    nothing moves; the very first dump when there is no other) and the last dump."""
    later = [d for d in dumps if d.t_s > 0]
    return (later[0] if later else dumps[0]), dumps[-1]


# ---- bridges -> bonds -----------------------------------------------------------------------

def bridge_bonds(bridges: Path, ids: np.ndarray, positions: np.ndarray, box: np.ndarray,
                 periodic) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bonds of the wet bridges (V_b > 0) of a bridges dump.

    ids (n,) and positions (n, 3) are the particles of the matching atoms dump; box (3, 2) in m.
    Returns topology (m, 2) particle indices, periodic image (m, 3) of the second particle
    (its shift in box lengths for the short branch vector) and V_b (m,) in m^3.  Bridges to
    particles missing from the atoms dump are dropped.
    """
    from coarse_grain.bridges import BridgeColumns, read_bridges
    from coarse_grain.dump_reader import DumpFormatError, iter_file

    with user_errors(DumpFormatError):
        snaps = list(iter_file(str(bridges)))
        if not snaps:
            raise UserError(f"{bridges}: no snapshot")
        b = read_bridges(snaps[-1], BridgeColumns())
    wet = b.volume > 0
    idi, idj, vol = b.id_i[wet], b.id_j[wet], b.volume[wet]
    order = np.argsort(ids)
    sid = ids[order]
    ki = np.clip(np.searchsorted(sid, idi), 0, len(sid) - 1)
    kj = np.clip(np.searchsorted(sid, idj), 0, len(sid) - 1)
    ok = (sid[ki] == idi) & (sid[kj] == idj)
    i, j = order[ki[ok]], order[kj[ok]]
    branch = positions[j] - positions[i]
    lengths = box[:, 1] - box[:, 0]
    image = np.zeros((len(i), 3), dtype=np.int32)
    for k in range(3):
        if periodic[k]:
            image[:, k] = -np.round(branch[:, k] / lengths[k]).astype(np.int32)
    return np.stack([i, j], axis=1), image, vol[ok]


def bridge_width(volume_m3: np.ndarray) -> np.ndarray:
    """Drawn bond width (m): the diameter of the sphere of the bridge's volume."""
    return 2.0 * np.cbrt(3.0 * np.asarray(volume_m3, float) / (4.0 * np.pi))


# ---- the OVITO scene ------------------------------------------------------------------------

def _colours(info: RunRecord):
    """(v_y Normalize in mm/s, v_y colormap, V_b Normalize in nL, V_b colormap)."""
    import matplotlib
    from matplotlib.colors import Normalize

    half = 500.0 * float(info.require("V"))                            # V/2 in mm/s
    vmax_nl = float((info.liquid or {}).get("max_bridge_volume") or 0.0) / NL
    return (Normalize(-half, half), matplotlib.colormaps[VY_CMAP],
            Normalize(0.0, vmax_nl if vmax_nl > 0 else 1.0), matplotlib.colormaps[VB_CMAP])


def _pipeline(dumps: list[Dump], info: RunRecord):
    """OVITO pipeline over the atoms dumps (one animation frame each) that adds the wet bridges
    as bonds and sets the particle and bond colours of the module docstring."""
    from ovito.io import import_file

    vy_norm, vy_cmap, vb_norm, vb_cmap = _colours(info)
    by_step = {d.step: d for d in dumps}
    pipe = import_file([str(d.atoms) for d in dumps])

    def colour_and_bridges(frame, data):
        step = int(data.attributes["Timestep"])
        d = by_step.get(step)
        p = data.particles_
        types = np.asarray(p.particle_types)
        rgb = vy_cmap(vy_norm(1e3 * np.asarray(p.velocities)[:, 1]))[:, :3]
        rgb[types == 2] = GREY_MINUS
        rgb[types == 3] = GREY_PLUS
        p.create_property("Color", data=rgb)
        data.attributes["Bridges"] = 0
        if d is None or d.bridges is None:
            return
        m = np.asarray(data.cell[...])                  # (3, 4): cell vectors, then the origin
        box = np.stack([m[:, 3], m[:, 3] + np.diag(m[:, :3])], axis=1)
        topo, image, vol = bridge_bonds(d.bridges, np.asarray(p.identifiers), np.asarray(p.positions),
                                        box, data.cell.pbc)
        bonds = p.create_bonds(count=len(topo))
        bonds.create_property("Topology", data=topo)
        bonds.create_property("Periodic Image", data=image)
        bonds.create_property("Width", data=bridge_width(vol))
        bonds.create_property("Color", data=vb_cmap(vb_norm(vol / NL))[:, :3])
        data.attributes["Bridges"] = int(len(topo))

    pipe.modifiers.append(colour_and_bridges)
    pipe.source.data.cell.vis.enabled = False
    pipe.source.data.particles.vis.scaling = PARTICLE_SCALE
    return pipe


def _viewport(pipe):
    """Perspective camera in front of the cell (at y < 0), looking along +y and TILT_DEG down, at
    a distance that frames the bed's width: the front face shows the band's cross-section above
    the slit, the top face its width at the free surface."""
    from ovito.vis import Viewport

    pos = np.asarray(pipe.compute(0).particles.positions)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    centre = 0.5 * (lo + hi)
    tilt = math.radians(TILT_DEG)
    direction = np.array([0.0, math.cos(tilt), -math.sin(tilt)])
    fov = math.radians(FOV_DEG)
    dist = FRAME * (hi[0] - lo[0]) / math.tan(fov)
    return Viewport(type=Viewport.Type.Perspective, camera_dir=tuple(direction), fov=fov,
                    camera_pos=tuple(centre - dist * direction))


def _render_rgb(vp, frame: int, size, ao: bool = False) -> np.ndarray:
    """(h, w, 3) uint8 Tachyon rendering of animation frame ``frame``, white margins cropped."""
    import tempfile

    from ovito.vis import TachyonRenderer
    from PIL import Image

    with tempfile.TemporaryDirectory(prefix="wetshear-render-") as tmp:
        f = Path(tmp) / "frame.png"
        vp.render_image(size=tuple(size), filename=str(f), background=(1, 1, 1), frame=frame,
                        renderer=TachyonRenderer(ambient_occlusion=ao, antialiasing_samples=4))
        rgb = np.asarray(Image.open(f).convert("RGB"))
    ink = np.any(rgb < 250, axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size == 0:
        return rgb
    pad = 6
    return rgb[max(rows[0] - pad, 0):rows[-1] + pad + 1, max(cols[0] - pad, 0):cols[-1] + pad + 1]


def _compose(rgb: np.ndarray, info: RunRecord, dump: Dump, n_bridges: int, title: str | None = None,
             dpi: int = COMPOSE_DPI) -> np.ndarray:
    """The rendering with a title and the two colour bars with units, as an (h, w, 3) uint8 image."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable

    vy_norm, vy_cmap, vb_norm, vb_cmap = _colours(info)
    img_h = WIDTH_IN * IMAGE_ASPECT
    H = img_h + EXTRA_IN
    fig = plt.figure(figsize=(WIDTH_IN, H), dpi=dpi)
    ax = fig.add_axes([0.0, 1.25 / H, 1.0, img_h / H])
    ax.imshow(rgb, interpolation="antialiased")          # aspect kept: white bands fill the rest
    ax.set_axis_off()
    head = title or f"{info.scene or ''}: t = {dump.t_s:.1f} s of shear (step {dump.step})"
    fig.text(0.5, 1 - 0.08 / H, f"{head}, {n_bridges} wet bridges", ha="center", va="top", fontsize=11)
    for x0, norm, cmap, label in (
            (0.06, vy_norm, vy_cmap, r"free particles: $v_y$ (mm/s)"),
            (0.56, vb_norm, vb_cmap, r"bridges: volume $V_b$ (nL); width $2(3V_b/4\pi)^{1/3}$")):
        cax = fig.add_axes([x0, 0.72 / H, 0.38, 0.16 / H])
        cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax, orientation="horizontal")
        cb.set_label(label, fontsize=9)
        cb.ax.tick_params(labelsize=8)
    fig.text(0.5, 0.1 / H, "grey: glued wall particles (dark: x < 0 half, v_y = -V/2; light: x > 0 half, "
             "v_y = +V/2); the slit is at x = 0 where the greys meet", ha="center", va="bottom", fontsize=8,
             color="0.3")
    fig.canvas.draw()
    out = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return out


def picture_size(dpi: int = COMPOSE_DPI) -> tuple[int, int]:
    """(width, height) in pixels of a picture written at ``dpi``."""
    return round(WIDTH_IN * dpi), round((WIDTH_IN * IMAGE_ASPECT + EXTRA_IN) * dpi)


def _write_png(img: np.ndarray, out: Path) -> None:
    from PIL import Image

    with atomic_path(out) as tmp:
        Image.fromarray(img).save(tmp, format="PNG")
        tmp.chmod(0o644)


def render_png(run: Path, out: Path, t_s: float | None = None, size=RENDER_SIZE,
               title: str | None = None, dpi: int = COMPOSE_DPI, dump: Dump | None = None,
               ao: bool = False) -> tuple[Path, Dump, float]:
    """Render the dump of ``run`` nearest ``t_s`` (s since shear start; None: the last), or
    ``dump``, to ``out``, a picture 10 in wide at ``dpi``; ``ao``: ambient occlusion (softer
    depth cues; 5-11 times the render time, measured on the demo dump).

    Returns (out, dump, wall seconds).  Raises OvitoMissing without OVITO."""
    require_ovito()
    run = Path(run)
    info = run_info(run)
    if dump is None:
        dump = nearest_dump(main_dumps(run, info), t_s)
    t0 = time.perf_counter()
    pipe = _pipeline([dump], info)
    pipe.add_to_scene()
    try:
        vp = _viewport(pipe)
        n_b = int(pipe.compute(0).attributes["Bridges"])
        img = _compose(_render_rgb(vp, 0, size, ao), info, dump, n_b, title, dpi)
    finally:
        pipe.remove_from_scene()
    out = Path(out)
    _write_png(img, out)
    return out, dump, time.perf_counter() - t0


def render_movie(run: Path, out: Path, stride: int = 1, size=MOVIE_SIZE, fps: int = 6,
                 progress=None, ao: bool = False) -> tuple[Path, int, float]:
    """Render every ``stride``-th main dump of ``run`` as a movie: .gif or .mp4 (workflow/report/movie.py).
    Returns (out, frames, wall seconds)."""
    require_ovito()
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise UserError(f"--out {out}: a movie must end in .mp4 or .gif")
    if stride < 1:
        raise UserError(f"--stride: must be >= 1, got {stride}")
    if suffix == ".mp4":
        from workflow.report.movie import ffmpeg_exe
        if ffmpeg_exe() is None:                 # before rendering for minutes
            raise UserError(f"--out {out}: MP4 needs an ffmpeg (`make viz` installs imageio-ffmpeg's); "
                            f"or write a .gif")
    run = Path(run)
    info = run_info(run)
    dumps = main_dumps(run, info)[::stride]
    t0 = time.perf_counter()
    pipe = _pipeline(dumps, info)
    pipe.add_to_scene()
    frames = []
    try:
        vp = _viewport(pipe)
        for k, d in enumerate(dumps):
            n_b = int(pipe.compute(k).attributes["Bridges"])
            frames.append(_compose(_render_rgb(vp, k, size, ao), info, d, n_b))
            if progress:
                progress(k + 1, len(dumps))
    finally:
        pipe.remove_from_scene()
    from workflow.report.movie import write_movie
    write_movie(frames, out, fps)
    return out, len(frames), time.perf_counter() - t0
