# SPDX-License-Identifier: GPL-2.0-or-later
"""One process per stage of a run folder: an exclusive OS lock (``fcntl.flock``) on the stage's
lock file (workflow.layout.lock_file: dem/.dem.lock, cg/.cg.lock, ...).

- A second process that wants the same lock stops at once with a UserError (exit 2) naming the
  holder's PID, which the holder writes into the lock file.
- The kernel releases an flock when the last descriptor of it closes, so a lock left by a killed
  process (SIGKILL included) never blocks: the next process takes it.  The DEM runner passes the
  descriptor to mpirun (``Lock.fd``), so the lock lasts as long as LIGGGHTS runs, even if the
  runner itself is killed.
- The holder removes the lock file when it releases the lock.  A process that opened the file
  just before that removal holds a lock on a deleted file: ``hold`` checks that the locked file
  is still the one at the path and tries again otherwise, so two processes never both hold it.
- Under the lock, the stage's stale temporary files (of a killed earlier run of it, made by
  workflow.atomic) are removed: nobody else can be writing them.

``acquire`` (for the one-shot CLI commands) keeps the lock until ``release_all``, which the
dispatcher calls when the command returns (and the kernel at the latest when the process ends).
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import sys
import time
from pathlib import Path

from workflow import layout
from workflow.atomic import remove_stale
from workflow.errors import UserError


class Lock:
    """A held lock: the open descriptor ``fd`` and the lock file ``path``."""

    def __init__(self, fd: int, path: Path):
        self.fd, self.path = fd, path

    def release(self) -> None:
        if self.fd < 0:
            return
        with contextlib.suppress(FileNotFoundError):
            if os.path.samestat(os.fstat(self.fd), os.stat(self.path)):
                os.unlink(self.path)
        os.close(self.fd)
        self.fd = -1


def _holder(fd: int) -> str:
    """The PID (and command) the holder wrote, waiting briefly for a holder that has just locked."""
    for _ in range(20):
        text = os.pread(fd, 512, 0).decode(errors="replace").strip()
        if text:
            return text.splitlines()[0]
        time.sleep(0.05)
    return "unknown"


def lock(path: Path, what: str) -> Lock:
    """Take the exclusive lock on ``path`` (created if missing); UserError if another process holds it."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise UserError(f"{path.parent}: exists and is not a directory") from None
    except OSError as exc:          # a read-only or full file system, no permission
        raise UserError(f"{path.parent}: cannot create the folder ({exc.strerror})") from None
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise UserError(f"{path}: cannot create the lock file ({exc.strerror}); is the runs root "
                            "writable?") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            pid = holder.split()[0] if holder != "unknown" else "unknown"
            raise UserError(f"{what} is in use by another process (PID {pid}; lock {path}): "
                            "wait for it to end or stop it") from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # locked a lock file its holder had just removed: take the new one
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()} {' '.join(sys.argv)}\n".encode(), 0)
    return Lock(fd, path)


@contextlib.contextmanager
def hold(run: Path, stage: str):
    """Hold the lock of ``stage`` in ``run`` (yields the Lock); stale temporaries removed first."""
    lk = stage_lock(run, stage)
    try:
        yield lk
    finally:
        lk.release()


def stage_lock(run: Path, stage: str) -> Lock:
    """Take the lock of ``stage`` in ``run`` and remove the stage's stale temporaries; a stage
    folder that is a symbolic link (runs/R/cg -> /elsewhere) is refused: a stage writes only into
    its own folders, never through a link."""
    folder = layout.STAGE_DIRS[stage](run)
    for d in (folder, *[q for q in folder.parents if q != Path(run) and Path(run) in q.parents]):
        if d.is_symlink():
            raise UserError(f"{d}: a symbolic link (to {d.resolve()}); a stage writes into its own folder only, "
                            "not through a link: replace the link by a folder")
    lk = lock(layout.lock_file(run, stage), f"{Path(run)} (stage {stage})")
    files, folders = layout.stage_temp_targets(run, stage)
    remove_stale(files, folders)
    return lk


_HELD: list[Lock] = []


def acquire(run: Path, stage: str) -> Lock:
    """``stage_lock``, kept until ``release_all`` (the dispatcher calls it after each command)."""
    lk = stage_lock(run, stage)
    _HELD.append(lk)
    return lk


def release_all() -> None:
    while _HELD:
        _HELD.pop().release()
