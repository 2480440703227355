# SPDX-License-Identifier: GPL-2.0-or-later
"""Dump readers: formats, streaming, and every error with file, timestep and line."""
import gzip
import warnings

import numpy as np
import pytest

from cg_synth import atoms_cols, snapshot_text, write
from coarse_grain.dump_reader import (DumpFormatError, TruncatedSnapshotWarning, expand_glob, iter_snapshots)
from coarse_grain.fields import CGConfig, make_setup

BOX = [(-0.01, 0.01), (0.0, 0.004), (0.0, 0.01)]


def cols(n=5, seed=0):
    rng = np.random.default_rng(seed)
    return atoms_cols(rng.uniform(-0.01, 0.01, n), rng.uniform(0, 0.004, n), rng.uniform(0, 0.01, n),
                      vy=rng.normal(size=n))


def test_plain_gz_and_many_snapshots_per_file(tmp_path):
    c1, c2 = cols(4, 1), cols(6, 2)
    write(tmp_path / "a.0.txt", snapshot_text(0, BOX, c1))
    write(tmp_path / "a.10.txt.gz", snapshot_text(10, BOX, c2) + snapshot_text(20, BOX, c1))
    snaps = list(iter_snapshots(expand_glob(str(tmp_path / "a.*"))))
    assert [s.step for s in snaps] == [0, 10, 20]
    assert [s.n for s in snaps] == [4, 6, 4]
    np.testing.assert_array_equal(snaps[1].column("vy"), c2["vy"])
    assert snaps[0].periodic == (True, True, False)
    np.testing.assert_array_equal(snaps[0].box, np.array(BOX))


def test_columns_found_by_header_name(tmp_path):
    c = cols(3)
    shuffled = {k: c[k] for k in reversed(list(c))}
    write(tmp_path / "s.txt", snapshot_text(5, BOX, shuffled))
    (snap,) = iter_snapshots([str(tmp_path / "s.txt")])
    np.testing.assert_array_equal(snap.column("x"), c["x"])
    np.testing.assert_array_equal(snap.column("radius"), c["radius"])


def test_natural_order_of_files(tmp_path):
    for step in (2000, 10000, 4000):
        write(tmp_path / f"atoms.{step}.txt", snapshot_text(step, BOX, cols(2)))
    assert [s.step for s in iter_snapshots(expand_glob(str(tmp_path / "atoms.*.txt")))] == [2000, 4000, 10000]


def test_truncated_last_snapshot_is_skipped_with_a_warning(tmp_path):
    text = snapshot_text(0, BOX, cols(5)) + snapshot_text(10, BOX, cols(5))
    cut = text[: len(text) - 40]  # the second snapshot loses its last rows
    write(tmp_path / "t.txt", cut)
    with pytest.warns(TruncatedSnapshotWarning, match="t.txt.*truncated"):
        snaps = list(iter_snapshots([str(tmp_path / "t.txt")]))
    assert [s.step for s in snaps] == [0]


def test_truncated_gzip_is_skipped_with_a_warning(tmp_path):
    raw = gzip.compress((snapshot_text(0, BOX, cols(50)) + snapshot_text(10, BOX, cols(50))).encode())
    (tmp_path / "t.txt.gz").write_bytes(raw[: len(raw) - 30])
    with pytest.warns(TruncatedSnapshotWarning):
        snaps = list(iter_snapshots([str(tmp_path / "t.txt.gz")]))
    assert [s.step for s in snaps] in ([0], [])


def _lines(step=7):
    return snapshot_text(step, BOX, cols(4)).splitlines()


@pytest.mark.parametrize("edit,message", [
    (lambda L: L.__setitem__(11, L[11] + " 1.0"), r"timestep 7, line 12: expected 12 columns, found 13"),
    (lambda L: L.__setitem__(10, " ".join(L[10].split()[:-1])), r"timestep 7, line 11: expected 12 columns, found 11"),
    (lambda L: L.__setitem__(12, L[12].replace(L[12].split()[3], "abc", 1)), r"timestep 7, line 13: non-numeric value 'abc'"),
    (lambda L: L.__setitem__(1, "seven"), r"line 2: timestep is not an integer"),
    (lambda L: L.__setitem__(2, "ITEM: NUMBER OF THINGS"), None),
    (lambda L: L.__setitem__(4, "ITEM: BOXES"), r"timestep 7, line 5: expected 'ITEM: BOX BOUNDS'"),
    (lambda L: L.__setitem__(6, "0.0 nope"), r"timestep 7, line 7: bad box bounds"),
    (lambda L: L.__setitem__(0, "hello"), r"line 1: expected 'ITEM: TIMESTEP'"),
])
def test_malformed_snapshot_errors_name_file_timestep_line(tmp_path, edit, message):
    lines = _lines()
    edit(lines)
    path = write(tmp_path / "bad.txt", snapshot_text(0, BOX, cols(4)) + "\n".join(lines) + "\n")
    with pytest.raises(DumpFormatError) as err:
        for snap in iter_snapshots([str(path)]):
            snap.data
    assert str(path) in str(err.value)
    if message:
        import re
        # line numbers of the second snapshot are offset by the first one's 13 lines
        m = re.search(r"line (\d+)", message)
        expect = message.replace(f"line {m.group(1)}", f"line {int(m.group(1)) + 13}") if m else message
        assert re.search(expect, str(err.value)), str(err.value)


def test_missing_required_column_is_an_error_naming_it(tmp_path):
    c = cols(3)
    del c["vy"]
    path = write(tmp_path / "m.txt", snapshot_text(3, BOX, c))
    (snap,) = iter_snapshots([str(path)])
    with pytest.raises(DumpFormatError, match=r"m.txt: snapshot at timestep 3 \(line 1\): missing required column 'vy'"):
        make_setup(snap, CGConfig())


def test_timesteps_must_increase(tmp_path):
    path = write(tmp_path / "d.txt", snapshot_text(10, BOX, cols(2)) + snapshot_text(10, BOX, cols(2)))
    with pytest.raises(DumpFormatError, match=r"timestep 10 \(line 12\): timestep does not come after timestep 10"):
        list(iter_snapshots([str(path)]))


def test_no_files_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no atoms dump files match"):
        expand_glob(str(tmp_path / "nothing.*"), "atoms dump")


def test_streaming_parses_only_what_is_used(tmp_path):
    # a malformed snapshot that is never looked at does not stop the others (lazy rows)
    good = snapshot_text(0, BOX, cols(3))
    bad = _lines(5)
    bad[10] = bad[10] + " 9"
    path = write(tmp_path / "s.txt", good + "\n".join(bad) + "\n" + snapshot_text(9, BOX, cols(3)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        snaps = list(iter_snapshots([str(path)]))
    assert [s.step for s in snaps] == [0, 5, 9]
    assert snaps[2].data.shape == (3, 12)
    with pytest.raises(DumpFormatError, match="timestep 5"):
        snaps[1].data
