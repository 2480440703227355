# SPDX-License-Identifier: GPL-2.0-or-later
"""One process per stage of a run folder: an exclusive OS lock (``fcntl.flock``) on the stage's
lock file (workflow.layout.lock_file: dem/.dem.lock, cg/.cg.lock, ...).

- A second process that wants the same lock stops at once with a UserError (exit 2) naming the
  holder's PID, which the holder writes into the lock file.
- The kernel releases an flock when the last descriptor of it closes, so a lock left by a killed
  process (SIGKILL included) never blocks: the next process takes it.  The DEM runner passes the
  descriptor to mpirun (``Lock.fd``), so the lock lasts as long as mpirun runs; mpirun ends with
  its runner, even one killed with SIGKILL (workflow/dem/runner.py: PR_SET_PDEATHSIG).  A lock
  still held after the process that took it has ended (a child it started lives on) is refused
  naming the processes that hold it (``busy_message``), not only the dead PID.
- The PID cannot be written (a full disk): the lock is released and the command stops with one
  line (UserError).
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


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat[stat.rindex(")") + 2] != "Z"
    except (OSError, ValueError, IndexError):
        return True


def _openers(fd: int) -> list[tuple[int, str]]:
    """(PID, command name) of the other processes that have the file of ``fd`` open (Linux /proc;
    [] where it cannot be read): the ones that may hold its flock."""
    st = os.fstat(fd)
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        pid = int(proc.name)
        if pid == os.getpid():
            continue
        try:
            for link in (proc / "fd").iterdir():
                try:
                    other = os.stat(link)
                except OSError:
                    continue
                if (other.st_dev, other.st_ino) == (st.st_dev, st.st_ino):
                    found.append((pid, (proc / "comm").read_text().strip()))
                    break
        except OSError:       # ended meanwhile, or not ours to read
            continue
    return found


def busy_message(fd: int, path: Path, what: str) -> str:
    """The one line for a lock ``path`` (open as ``fd``) that another process holds: the PID the
    holder wrote, or, when that process has ended (a runner killed with SIGKILL whose mpirun or
    LIGGGHTS lives on with the inherited lock), the processes that still hold it."""
    holder = _holder(fd)
    pid = holder.split()[0] if holder != "unknown" else "unknown"
    if pid.isdigit() and not _alive(int(pid)):
        others = _openers(fd)
        who = ", ".join(f"{p} ({c})" for p, c in others) if others else "a process it started"
        one = len(others) <= 1
        return (f"{what} is still locked by {'PID ' if others else ''}{who}, left behind by PID {pid}, which took the "
                f"lock {path} and has ended (e.g. the mpirun or LIGGGHTS of a killed `wetshear dem run`): wait for "
                f"{'it' if one else 'them'} to end or stop {'it' if one else 'them'}"
                + (f" (kill {' '.join(str(p) for p, _ in others)})" if others else ""))
    return (f"{what} is in use by another process (PID {pid}; lock {path}): "
            "wait for it to end or stop it")


def held_by(path: Path, what: str) -> str | None:
    """None if nobody holds the lock ``path`` now (or it does not exist), else the message of
    ``busy_message``; the lock is not taken (a look, e.g. by the sweep before it starts its jobs)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return busy_message(fd, Path(path), what)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def lock(path: Path, what: str) -> Lock:
    """Take the exclusive lock on ``path`` (created if missing); UserError if another process holds it."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise UserError(f"{path.parent}: exists and is not a directory") from None
    except OSError as exc:          # a read-only or full file system, no permission, a name too long
        raise UserError(f"{layout.short(path.parent)}: cannot create the folder ({exc.strerror})") from None
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise UserError(f"{layout.short(path)}: cannot create the lock file ({exc.strerror}); is the runs root "
                            "writable?") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            msg = busy_message(fd, path, what)
            os.close(fd)
            raise UserError(msg) from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # locked a lock file its holder had just removed: take the new one
    held = Lock(fd, path)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {' '.join(sys.argv)}\n".encode(), 0)
    except OSError as exc:          # a full disk (ENOSPC), a quota (EDQUOT), an I/O error
        held.release()
        raise UserError(f"{layout.short(path)}: cannot write the lock file ({exc.strerror}): is the file system of "
                        "the runs root full?") from None
    return held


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
