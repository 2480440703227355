# SPDX-License-Identifier: GPL-2.0-or-later
"""Movie files from RGB frames: GIF (Pillow, one palette shared by all frames so a colour bar keeps
its colours from frame to frame) and MP4 (H.264 by an ffmpeg: the one on PATH, else the binary
that the imageio-ffmpeg wheel ships, part of `make viz`).  Both written atomically."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

from workflow.atomic import atomic_path
from workflow.errors import UserError


def ffmpeg_exe() -> str | None:
    """An ffmpeg executable: the one on PATH, else imageio-ffmpeg's; None without either."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    try:
        import imageio_ffmpeg
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return None


def _same_size(frames: list[np.ndarray], even: bool) -> list[np.ndarray]:
    h = min(f.shape[0] for f in frames)
    w = min(f.shape[1] for f in frames)
    if even:                                    # H.264 with yuv420p needs even sizes
        h, w = h // 2 * 2, w // 2 * 2
    return [np.ascontiguousarray(f[:h, :w, :3], dtype=np.uint8) for f in frames]


def write_gif(frames: list[np.ndarray], out: Path, fps: float) -> Path:
    """Animated GIF of (h, w, 3) uint8 frames, looping, ``fps`` frames per second."""
    from PIL import Image

    frames = _same_size(frames, even=False)
    # one adaptive palette for all frames, from the distinct colours of a sample of them (each
    # counted once, so that a colour few pixels have, the top of a colour bar, keeps its entry)
    step = max(1, len(frames) // 16)
    sample = np.unique(np.concatenate([f[::2, ::2].reshape(-1, 3) for f in frames[::step]]), axis=0)
    side = int(np.ceil(np.sqrt(len(sample))))
    pad = np.zeros((side * side - len(sample), 3), np.uint8) + sample[:1]
    pal = Image.fromarray(np.concatenate([sample, pad]).reshape(side, side, 3)).quantize(
        256, method=Image.Quantize.MEDIANCUT)
    ims = [Image.fromarray(f).quantize(palette=pal, dither=Image.Dither.NONE) for f in frames]
    with atomic_path(out) as tmp:
        ims[0].save(tmp, format="GIF", save_all=True, append_images=ims[1:],
                    duration=int(round(1000 / fps)), loop=0, optimize=False)
        tmp.chmod(0o644)
    return Path(out)


def write_mp4(frames: list[np.ndarray], out: Path, fps: float) -> Path:
    """H.264 MP4 of (h, w, 3) uint8 frames; a UserError when no ffmpeg is at hand."""
    exe = ffmpeg_exe()
    if exe is None:
        raise UserError(f"{out}: MP4 needs an ffmpeg (`make viz` installs imageio-ffmpeg's); "
                        f"or write a .gif")
    frames = _same_size(frames, even=True)
    h, w = frames[0].shape[:2]
    with atomic_path(out) as tmp:
        mp4 = Path(f"{tmp}.mp4")                 # ffmpeg picks the container from the suffix
        try:
            cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                   "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-an", "-vcodec", "libx264",
                   "-pix_fmt", "yuv420p", str(mp4)]
            proc = subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames),
                                  capture_output=True, check=False)
            if proc.returncode != 0:
                raise RuntimeError(f"ffmpeg failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
            os.replace(mp4, tmp)
        finally:
            mp4.unlink(missing_ok=True)
        tmp.chmod(0o644)
    return Path(out)


def write_movie(frames: list[np.ndarray], out: Path, fps: float) -> Path:
    """GIF or MP4 by the suffix of ``out``."""
    suffix = Path(out).suffix.lower()
    if suffix == ".gif":
        return write_gif(frames, out, fps)
    if suffix == ".mp4":
        return write_mp4(frames, out, fps)
    raise UserError(f"{out}: a movie must end in .gif or .mp4")
