# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's pictures section: the DEM as people picture it (the first and the last snapshot side
by side, rendered with OVITO: workflow/report/render_dem.py) and the fields in motion (the Q/Q0
animation of DEM and continuum: workflow/report/animation.py).

``pictures_section`` writes the files into the report folder and returns the section's HTML,
images embedded (base64) like the report's other figures.  Without OVITO the snapshots are left
out with a line saying why and how to get them; the animation needs only matplotlib.
"""
from __future__ import annotations

import base64
import html
from pathlib import Path

from workflow.errors import UserError
from workflow.report import render_dem
from workflow.report.animation import write_fields_animation
from workflow.report.numbers import numbers_in

SNAPSHOT_DPI = 90                    # 900 px wide each: two side by side fill the page


def _embed(path: Path, alt: str, mime: str, width: str = "100%") -> str:
    b64 = base64.b64encode(Path(path).read_bytes()).decode()
    return (f'<figure style="margin:0;width:{width}"><img alt="{html.escape(alt)}" '
            f'src="data:{mime};base64,{b64}" style="width:100%">'
            f'<figcaption>{html.escape(alt)} (<a href="{Path(path).name}">{Path(path).name}</a>)'
            f'</figcaption></figure>')


def snapshots_html(run: Path, rdir: Path) -> str:
    """Render the first and last snapshot into ``rdir`` (dem_first.png, dem_last.png) and return
    them side by side; or the line saying why they are left out."""
    reason = render_dem.ovito_missing_reason()
    if reason:
        return f"<p>The DEM snapshots are left out: {html.escape(reason)}.</p>"
    try:
        dumps = render_dem.main_dumps(run)
    except UserError as exc:                   # e.g. the dumps were deleted to save space
        return f"<p>The DEM snapshots are left out: {numbers_in(str(exc))}.</p>"
    first, last = render_dem.first_and_last(dumps)
    figs = []
    for dump, name in ((first, "dem_first.png"), (last, "dem_last.png")):
        out, _, _ = render_dem.render_png(run, Path(rdir) / name, dump=dump, dpi=SNAPSHOT_DPI)
        figs.append(_embed(out, f"t = {dump.t_s:.1f} s of shear", "image/png", "49.5%"))
    return ('<div style="display:flex;gap:1%;align-items:flex-start">' + "".join(figs) + "</div>"
            "<p>Particles drawn at 60 % of their radius and coloured by their velocity v_y along the slit "
            "(blue: with the x &lt; 0 half, red: with the x &gt; 0 half, white: the shear band above the "
            "slit); wet liquid bridges drawn between the particle centres, as wide as the sphere of their "
            "volume and coloured by it; glued wall particles grey. Look for the band widening from the "
            "slit to the surface and for the large (yellow) bridges gathering beside it as the shear "
            "goes on: the liquid peak of docs/model.md §2. `wetshear render RUN --movie` shows the whole "
            "shear.</p>")


def animation_html(dem, Qc_dem, cmp, rdir: Path) -> str:
    """Write Q_fields.gif (+ .mp4 with an ffmpeg) into ``rdir`` and return it embedded."""
    gif, mp4 = write_fields_animation(dem, Qc_dem, cmp, Path(rdir) / "Q_fields.gif")
    link = f' An MP4 of the same: <a href="{mp4.name}">{mp4.name}</a>.' if mp4 else ""
    return (_embed(gif, f"Q/Q0(x, z) of the DEM and the calibrated continuum, one frame per CG "
                        f"window ({dem.Q.shape[0]} frames)", "image/gif")
            + "<p>The colour scale is the same in both panels and all frames. Red circles: each model's "
              "peak position x_c at the comparison heights (dotted lines); white crosses: the DEM's x_c "
              "on the continuum panel. Look for the peak moving away from the slit (x = 0) and how "
              f"closely the continuum's peak follows the DEM's.{link}</p>")


def pictures_section(run: Path, rdir: Path, dem, Qc_dem, cmp) -> str:
    """The HTML of the two sub-sections "The DEM" and "The fields in motion"."""
    return ("<h2>The DEM: first and last snapshot</h2>" + snapshots_html(Path(run), rdir)
            + "<h2>The fields in motion</h2>" + animation_html(dem, Qc_dem, cmp, rdir))
