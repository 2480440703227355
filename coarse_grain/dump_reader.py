# SPDX-License-Identifier: GPL-2.0-or-later
"""Streaming readers for LIGGGHTS/LAMMPS text dumps (`dump custom` and `dump local`).

A dump file holds one or many snapshots, each::

    ITEM: TIMESTEP
    <step>
    ITEM: NUMBER OF ATOMS        (dump custom)   |  ITEM: NUMBER OF ENTRIES  (dump local)
    <n>
    ITEM: BOX BOUNDS pp pp ff    (3 lines "lo hi", or "lo hi tilt" for a triclinic box)
    ITEM: ATOMS id type x ...    |  ITEM: ENTRIES c_pgl[1] c_pgl[2] ...
    <n rows>

Files may be plain text or gzip (``.gz``).  Snapshots are yielded one at a time, so memory
does not grow with the length of the run.  A snapshot cut short by the end of the *last*
file of a sequence (a dump still being written) is skipped with a warning; an empty file,
a file cut short with later files after it, and any other defect are a
:class:`DumpFormatError` naming the file, the snapshot's timestep and the line.
"""
from __future__ import annotations

import glob
import gzip
import io
import os
import re
import stat
import warnings
from collections.abc import Iterator, Sequence

import numpy as np


class DumpFormatError(ValueError):
    """A malformed dump; the message names the file, the timestep and the line number."""


class TruncatedSnapshotWarning(UserWarning):
    """The last snapshot of a file was cut short (skipped)."""


class Snapshot:
    """One snapshot of a dump; its rows are parsed on first access of ``data``.

    step: timestep; box: (3, 2) lo/hi bounds in the dump's length unit; periodic: per axis
    (x, y, z) whether the boundary flag is "pp"; columns: header names (for `dump local`
    the names LIGGGHTS printed, e.g. ``c_pgl[1]``); data: (n, ncol) float array;
    line: 1-based line number of its "ITEM: TIMESTEP" in ``path``.  Lazy parsing lets a
    reader stream past snapshots another MPI rank handles at the cost of reading lines only.
    """

    def __init__(self, path: str, step: int, box: np.ndarray, periodic: tuple[bool, bool, bool],
                 columns: list[str], rows: list[str] | np.ndarray, kind: str, line: int = 0,
                 first_row_line: int = 0):
        self.path, self.step, self.box, self.periodic = path, step, box, periodic
        self.columns, self.kind, self.line = columns, kind, line
        self._first = first_row_line
        self._index = {name: k for k, name in enumerate(columns)}
        if isinstance(rows, np.ndarray):
            self._data, self._rows = rows, None
        else:
            self._data, self._rows = None, rows

    @property
    def data(self) -> np.ndarray:
        if self._data is None:
            self._data = _parse_rows(self._rows, len(self.columns), self.path, self.step, self._first)
            self._rows = None
        return self._data

    @property
    def n(self) -> int:
        return len(self._rows) if self._data is None else self._data.shape[0]

    def where(self) -> str:
        return f"{self.path}: snapshot at timestep {self.step} (line {self.line})"

    def row_where(self, row: int) -> str:
        """Where row ``row`` (0-based) is: its line in the file (or its row number for a
        snapshot made in memory, which has no line numbers)."""
        at = f"line {self._first + row}" if self._first else f"row {row + 1}"
        return f"{self.path}: snapshot at timestep {self.step}, {at}"

    def has(self, name: str) -> bool:
        return name in self._index

    def column(self, name: str) -> np.ndarray:
        """The column called ``name`` (header name); a DumpFormatError if it is missing."""
        try:
            k = self._index[name]
        except KeyError:
            raise DumpFormatError(f"{self.where()}: missing required column '{name}' "
                                  f"(columns: {' '.join(self.columns)})") from None
        return self.data[:, k]

    def require(self, names: Sequence[str]) -> None:
        for name in names:
            if name not in self._index:
                self.column(name)


def natural_key(path: str):
    """Sort key that orders atoms.2000.txt before atoms.10000.txt."""
    return [int(tok) if tok.isdigit() else tok for tok in re.split(r"(\d+)", os.path.basename(path))]


def expand_glob(pattern: str, what: str = "dump", inside: str | None = None) -> list[str]:
    """Files matching ``pattern`` in natural order; a clear error if there are none.  With
    ``inside`` (a run folder), every file must be a regular file there: not a symbolic link, and
    resolving inside ``inside`` (a link out of the run would be read, and its lines quoted in the
    errors); a ValueError naming the first that is not, before any is read."""
    paths = sorted(glob.glob(pattern), key=natural_key)
    if not paths:
        raise FileNotFoundError(f"no {what} files match '{pattern}'")
    dirs = [p for p in paths if os.path.isdir(p)]
    if dirs:
        raise ValueError(f"{dirs[0]}: is a directory, not a file ({what} pattern '{pattern}')")
    if inside is not None:
        base = os.path.realpath(inside)
        for p in paths:
            real = os.path.realpath(p)
            if os.path.islink(p) or not stat.S_ISREG(os.lstat(p).st_mode):
                raise ValueError(f"{p}: not a regular file (a symbolic link, a pipe or a device); only the run's own "
                                 f"{what} files are read: replace it by the file itself")
            if os.path.commonpath([base, real]) != base:
                raise ValueError(f"{p}: resolves to a file outside the run {inside}; only the run's own {what} files "
                                 "are read")
    return paths


def _open_regular(path: str):
    """``path`` opened for reading in binary, if it is a regular file (a pipe or a device is
    refused before any of it is read: O_NONBLOCK, so that opening a pipe does not wait)."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise DumpFormatError(f"{path}: not a regular file (a pipe, a socket or a device), not a dump")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


class _GzipFile(gzip.GzipFile):
    """A GzipFile that closes the file it reads (gzip.GzipFile leaves a given fileobj open)."""

    def close(self):
        raw = self.fileobj
        try:
            super().close()
        finally:
            if raw is not None:
                raw.close()


def _open_text(path: str):
    raw = _open_regular(path)
    if path.endswith(".gz"):
        return io.TextIOWrapper(_GzipFile(fileobj=raw, mode="rb"), encoding="ascii", errors="replace")
    return io.TextIOWrapper(raw, encoding="ascii", errors="replace")


#: the longest line a dump may have (a row of a few dozen numbers is < 1 kB): a file without line
#: breaks (binary, a file of NULs) is refused after reading this much, not read whole into memory
MAX_LINE_CHARS = 1 << 16


class _Lines:
    """Line iterator that counts line numbers (1-based) and reports end of file as None; a line
    longer than MAX_LINE_CHARS is a DumpFormatError (``path`` names the file)."""

    def __init__(self, fh, path: str = "<dump>"):
        self._fh = fh
        self._path = path
        self.lineno = 0

    def _read(self) -> str:
        line = self._fh.readline(MAX_LINE_CHARS + 1)
        if len(line) > MAX_LINE_CHARS:
            raise DumpFormatError(f"{self._path}: line {self.lineno + 1} is longer than {MAX_LINE_CHARS} characters "
                                  "(a binary file, or not a LIGGGHTS text dump)")
        return line

    def next(self) -> str | None:
        line = self._read()
        if not line:
            return None
        self.lineno += 1
        return line

    def take(self, n: int) -> list[str]:
        out = []
        for _ in range(n):
            line = self._read()
            if not line:
                break
            self.lineno += 1
            out.append(line)
        return out


class _Truncated(Exception):
    pass


def _parse_rows(rows: list[str], ncol: int, path: str, step: int, first_line: int) -> np.ndarray:
    """Rows of numbers -> (n, ncol) array; on any defect find the first bad line and say so."""
    if not rows:
        return np.zeros((0, ncol))
    try:
        arr = np.array(" ".join(rows).split(), dtype=float)
    except ValueError:
        arr = None
    if arr is not None and arr.size == len(rows) * ncol:
        arr = arr.reshape(len(rows), ncol)
        # equal total count can still hide a short row next to a long one: check cheaply
        counts = np.fromiter((r.count(" ") for r in rows), dtype=np.int64, count=len(rows))
        if counts.min() == counts.max():
            return arr
    for k, row in enumerate(rows):  # slow path: locate the defect
        toks = row.split()
        where = f"{path}: snapshot at timestep {step}, line {first_line + k}"
        if len(toks) != ncol:
            raise DumpFormatError(f"{where}: expected {ncol} columns, found {len(toks)}")
        for tok in toks:
            try:
                float(tok)
            except ValueError:
                raise DumpFormatError(f"{where}: non-numeric value '{tok}'") from None
    return np.array([row.split() for row in rows], dtype=float)  # only the spacing differed


def _expect_item(lines: _Lines, prefix: str, path: str, step, at_start: bool = False) -> str | None:
    line = lines.next()
    if line is None:
        if at_start:
            return None
        raise _Truncated()
    if not line.startswith(prefix):
        st = f"timestep {step}" if step is not None else "start of snapshot"
        raise DumpFormatError(f"{path}: snapshot at {st}, line {lines.lineno}: expected '{prefix}', "
                              f"found '{line.strip()[:60]}'")
    return line


def _int_line(lines: _Lines, path: str, step, what: str) -> int:
    line = lines.next()
    if line is None:
        raise _Truncated()
    try:
        return int(line.strip())
    except ValueError:
        st = f"timestep {step}" if step is not None else "start of snapshot"
        raise DumpFormatError(f"{path}: snapshot at {st}, line {lines.lineno}: "
                              f"{what} is not an integer: '{line.strip()[:40]}'") from None


def _read_snapshot(lines: _Lines, path: str) -> Snapshot | None:
    """Read one snapshot (None at a clean end of file); its rows are parsed lazily."""
    if _expect_item(lines, "ITEM: TIMESTEP", path, None, at_start=True) is None:
        return None
    start = lines.lineno
    step = _int_line(lines, path, None, "timestep")
    head = _expect_item(lines, "ITEM: NUMBER OF", path, step)
    kind = "atoms" if "ATOMS" in head else "entries"
    n = _int_line(lines, path, step, "number of rows")
    if n < 0:
        raise DumpFormatError(f"{path}: snapshot at timestep {step}, line {lines.lineno}: negative count {n}")
    bounds = _expect_item(lines, "ITEM: BOX BOUNDS", path, step)
    flags = bounds.split()[3:]
    flags = [f for f in flags if f not in ("xy", "xz", "yz")]
    periodic = tuple((flags[k] == "pp") if k < len(flags) else False for k in range(3))
    box = np.zeros((3, 2))
    for k in range(3):
        line = lines.next()
        if line is None:
            raise _Truncated()
        toks = line.split()
        try:
            box[k] = [float(toks[0]), float(toks[1])]
        except (ValueError, IndexError):
            raise DumpFormatError(f"{path}: snapshot at timestep {step}, line {lines.lineno}: "
                                  f"bad box bounds '{line.strip()[:60]}'") from None
    header = _expect_item(lines, "ITEM: ATOMS" if kind == "atoms" else "ITEM: ENTRIES", path, step)
    columns = header.split()[2:]
    if not columns:
        raise DumpFormatError(f"{path}: snapshot at timestep {step}, line {lines.lineno}: no column names")
    first = lines.lineno + 1
    rows = lines.take(n)
    if len(rows) < n or (rows and not rows[-1].endswith("\n")):  # cut short by end of file
        raise _Truncated()
    return Snapshot(path=path, step=step, box=box, periodic=periodic, columns=columns, rows=rows,
                    kind=kind, line=start, first_row_line=first)


def iter_file(path: str, last: bool = True) -> Iterator[Snapshot]:
    """Snapshots of one file in order.

    An empty file is an error.  A snapshot cut short by the end of the file is skipped
    with a warning when ``last`` (the newest file of a dump still being written), else it
    is an error (later files follow: the dump was damaged, not unfinished)."""
    with _open_text(path) as fh:
        lines = _Lines(fh, path)
        while True:
            try:
                snap = _read_snapshot(lines, path)
            except _Truncated:
                _cut_short(path, f"last snapshot (from line {lines.lineno}) is truncated", last)
                return
            except (OSError, EOFError) as exc:  # e.g. a gzip stream cut short
                _cut_short(path, f"unreadable after line {lines.lineno} ({exc})", last)
                return
            if snap is None:
                if lines.lineno == 0:
                    raise DumpFormatError(f"{path}: empty dump file (no snapshot)")
                return
            yield snap


def _cut_short(path: str, what: str, last: bool) -> None:
    if not last:
        raise DumpFormatError(f"{path}: {what}, and later dump files follow it (damaged dump)")
    warnings.warn(f"{path}: {what}: skipped", TruncatedSnapshotWarning, stacklevel=3)


def iter_snapshots(paths: Sequence[str]) -> Iterator[Snapshot]:
    """Snapshots of many files (in the given order), one at a time; timesteps must increase.
    Only the last file may end in a truncated snapshot (see :func:`iter_file`)."""
    last = None
    for k, path in enumerate(paths):
        for snap in iter_file(path, last=k == len(paths) - 1):
            if last is not None and snap.step <= last[0]:
                raise DumpFormatError(f"{snap.where()}: timestep does not come after "
                                      f"timestep {last[0]} of {last[1]}")
            last = (snap.step, path)
            yield snap
