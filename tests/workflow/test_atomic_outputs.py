# SPDX-License-Identifier: GPL-2.0-or-later
"""Atomic outputs get the normal file mode, JSON never holds NaN/Infinity tokens, stale
temporaries are removed selectively, and the in-process lock API behaves (workflow/atomic.py,
workflow/locks.py)."""
from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from bad_input import no_nan_tokens
from workflow.atomic import atomic_path, dumps, remove_stale, temp_glob, write_json
from workflow.cli.main import main
from workflow.errors import UserError
from workflow.locks import lock


def _strict(text: str):
    def bad(token):
        raise AssertionError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=bad)


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_atomic_files_get_the_umask_mode(tmp_path, umask):
    old = os.umask(umask)
    try:
        write_json(tmp_path / "a.json", {"x": 1})
        with atomic_path(tmp_path / "t.txt") as tmp:
            np.savetxt(tmp, np.eye(2))  # as the DEM runner writes its thermo chunks
        plain = tmp_path / "plain"
        plain.write_text("")
    finally:
        os.umask(old)
    want = stat.S_IMODE(plain.stat().st_mode)
    assert want == 0o666 & ~umask
    for name in ("a.json", "t.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == want, name
    assert not list(tmp_path.glob(".*.tmp"))


def test_cli_outputs_get_the_normal_mode(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        assert main(["continuum", "--model", "simplified", "--W", "3", "--nx", "40", "--times", "1",
                     "--out", str(tmp_path / "c.h5")]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "c.h5").stat().st_mode) == 0o644


def test_dumps_writes_null_for_nan_and_inf(tmp_path):
    data = {"a": float("nan"), "b": [np.inf, -np.inf, 1.5], "c": np.float64("nan"), "d": np.arange(2),
            "e": {"f": np.bool_(True)}}
    text = dumps(data)
    no_nan_tokens(text)
    assert _strict(text) == {"a": None, "b": [None, None, 1.5], "c": None, "d": [0, 1], "e": {"f": True}}
    write_json(tmp_path / "x.json", data)
    assert _strict((tmp_path / "x.json").read_text())["b"] == [None, None, 1.5]


def test_cli_json_has_no_nan_tokens(capsys):
    """A band wider than the cell: no peak, x_c is undefined -> null, not NaN."""
    assert main(["analytic", "drift", "--W", "100", "--times", "1,2", "--json"]) == 0
    out = capsys.readouterr().out
    no_nan_tokens(out)
    assert all(f["x_c"] is None for f in _strict(out)["features"])


def test_atomic_path_refuses_a_directory(tmp_path):
    with pytest.raises(UserError, match="is a directory"):
        with atomic_path(tmp_path):
            pass


def test_remove_stale_is_selective(tmp_path):
    mine = tmp_path / temp_glob("study.json").replace("*", "abc")
    other = tmp_path / temp_glob("variants.json").replace("*", "abc")
    sub = tmp_path / "report"
    sub.mkdir()
    any_tmp = sub / ".x.png.q.tmp"
    for p in (mine, other, any_tmp):
        p.write_text("")
    gone = remove_stale([tmp_path / "study.json"], [sub])
    assert sorted(gone) == sorted([mine, any_tmp]) and other.exists()


def test_lock_refuses_a_second_holder_and_is_released(tmp_path):
    path = tmp_path / "d" / ".x.lock"
    first = lock(path, "the thing")
    assert path.read_text().split()[0] == str(os.getpid())
    with pytest.raises(UserError, match=f"the thing is in use by another process \\(PID {os.getpid()}"):
        lock(path, "the thing")
    first.release()
    assert not path.exists()
    again = lock(path, "the thing")  # free again
    again.release()


def test_a_read_only_folder_is_one_clear_error(tmp_path, monkeypatch):
    """A writer whose folder cannot take a file (read-only or full file system): UserError naming
    the output, not an OSError traceback (dem-settings in a read-only runs root raised one)."""
    import errno
    import tempfile

    import pytest

    from workflow.atomic import write_json
    from workflow.errors import UserError

    def refuse(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(UserError, match=r"out\.json: cannot write \(Read-only file system\)"):
        write_json(tmp_path / "out.json", {"a": 1})
    assert not (tmp_path / "out.json").exists()
