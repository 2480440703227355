# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear cg` on damaged copies of the real tiny-scene dumps (session fixture `tiny_run`).

Every bad value that would enter the fields, every empty or missing snapshot, a grid that
holds no particle and two conflicting sources are refused: exit code 2, exactly one line
on stderr that names the file (and the timestep, line and column of the bad value), no
traceback, and the output file neither created nor changed.  Absent liquid columns (a dry
dump) stay allowed and are said so.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from coarse_grain.checks import conservation_error
from coarse_grain.dump_reader import DumpFormatError, natural_key

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "workflow.cli", "cg"]
N_FILES = 6          # snapshots copied from the tiny run (window 2: 3 windows)
FIRST_ROW_LINE = 10  # a LIGGGHTS dump of one snapshot: its first row is on line 10
LIQUID = ("f_liquidFilmVolume", "f_liquidBridgeShare")
pytestmark = pytest.mark.dem


@pytest.fixture(scope="module")
def base(tiny_run, tmp_path_factory):
    """The first N_FILES atoms + bridges dumps of the tiny run (wet), and a dry copy of the atoms."""
    src = tiny_run / "dem" / "dumps"
    d = tmp_path_factory.mktemp("tiny_dumps")
    (d / "wet").mkdir()
    (d / "dry").mkdir()
    atoms = sorted(src.glob("atoms.*.txt"), key=lambda p: natural_key(str(p)))[:N_FILES]
    assert len(atoms) == N_FILES
    for a in atoms:
        shutil.copy(a, d / "wet" / a.name)
        shutil.copy(src / a.name.replace("atoms", "bridges"), d / "wet" / a.name.replace("atoms", "bridges"))
        lines = a.read_text().splitlines()
        names = lines[8].split()[2:]
        keep = [k for k, n in enumerate(names) if n not in LIQUID]
        assert len(keep) == len(names) - 2, names
        out = lines[:8] + ["ITEM: ATOMS " + " ".join(names[k] for k in keep)]
        out += [" ".join(row.split()[k] for k in keep) for row in lines[9:]]
        (d / "dry" / a.name).write_text("\n".join(out) + "\n")
    return d


def _files(d: Path, kind: str) -> list[Path]:
    return sorted(d.glob(f"{kind}.*.txt"), key=lambda p: natural_key(str(p)))


def _step(path: Path) -> int:
    return int(path.read_text().split("\n", 2)[1])


def set_value(path: Path, row: int, column: str | int, value: str) -> tuple[int, int]:
    """Replace the value of data row ``row`` (0-based) in ``column`` (header name, or a 1-based
    number); returns (line, 1-based column) of the change."""
    lines = path.read_text().split("\n")
    names = lines[8].split()[2:]
    col = names.index(column) if isinstance(column, str) else column - 1
    toks = lines[FIRST_ROW_LINE - 1 + row].split()
    toks[col] = value
    lines[FIRST_ROW_LINE - 1 + row] = " ".join(toks)
    path.write_text("\n".join(lines))
    return FIRST_ROW_LINE + row, col + 1


def box_hi(path: Path, axis: int) -> float:
    return float(path.read_text().split("\n")[5 + axis].split()[1])


# --- the edits: each takes the copied dump folder and returns the substrings the one error
# line must hold (file, timestep, line, column, rule) -------------------------------------
def _value(kind, index, row, column, value, rule):
    def edit(d):
        path = _files(d, kind)[index]
        line, col = set_value(path, row, column, value)
        name = column if isinstance(column, str) else path.read_text().split("\n")[8].split()[2 + col - 1]
        return [f"{path}: snapshot at timestep {_step(path)}, line {line}, column {col} '{name}'", rule]
    return edit


def _outside_z(d):
    path = _files(d, "atoms")[3]
    line, col = set_value(path, 40, "z", repr(box_hi(path, 2) + 0.01))
    return [f"{path}: snapshot at timestep {_step(path)}, line {line}, column {col} 'z'", "inside the box along z"]


def _negative_bridges(d):
    path = _files(d, "bridges")[4]
    for row in range(10):
        line, col = set_value(path, 20 + row, 10, "-1e-06")
    return [f"line {FIRST_ROW_LINE + 20}, column 10", "= -1e-06", "bridge volume must be finite and >= 0",
            "10 bad rows", str(path)]


def _zero_atoms(d):
    path = _files(d, "atoms")[2]
    lines = path.read_text().split("\n")
    lines[3] = "0"
    path.write_text("\n".join(lines[:9]) + "\n")
    return [f"{path}: snapshot at timestep {_step(path)}", "0 atoms"]


def _empty(kind, index):
    def edit(d):
        path = _files(d, kind)[index]
        path.write_text("")
        return [f"{path}: empty dump file"]
    return edit


def _cut_short(d):
    path = _files(d, "atoms")[2]
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    return [str(path), "truncated", "later dump files follow"]


def _drop_film_column(d):
    """One later snapshot lacks the film column that the first one has: not zero liquid."""
    path = _files(d, "atoms")[3]
    lines = path.read_text().splitlines()
    names = lines[8].split()[2:]
    k = names.index(LIQUID[0])
    out = lines[:8] + ["ITEM: ATOMS " + " ".join(n for n in names if n != LIQUID[0])]
    out += [" ".join(t for j, t in enumerate(row.split()) if j != k) for row in lines[9:]]
    path.write_text("\n".join(out) + "\n")
    return [f"{path}: snapshot at timestep {_step(path)}", f"lacks the liquid column '{LIQUID[0]}'"]


def _none(d):
    return []


# name, dump folder (wet/dry), edit, extra options, output file exists before
CASES = [
    ("nan-film", "wet", _value("atoms", 3, 100, "f_liquidFilmVolume", "nan", "= nan: must be finite and >= 0"), [], True),
    ("nan-film-first-snapshot", "wet", _value("atoms", 0, 7, "f_liquidFilmVolume", "nan", "must be finite"), [], False),
    ("negative-film", "wet", _value("atoms", 5, 300, "f_liquidFilmVolume", "-1e-12", "= -1e-12"), [], False),
    ("nan-share", "wet", _value("atoms", 4, 200, "f_liquidBridgeShare", "nan", "must be finite and >= 0"), [], True),
    ("nan-bridge-volume", "wet", _value("bridges", 3, 5, 10, "nan", "bridge volume must be finite and >= 0"), [], True),
    ("negative-bridge-volumes", "wet", _negative_bridges, [], False),
    ("inf-bridge-position", "wet", _value("bridges", 2, 9, 3, "inf", "= inf: must lie inside the box along z"), [], False),
    ("non-integer-bridge-id", "wet", _value("bridges", 2, 9, 8, "3.5", "atom id must be an integer"), [], False),
    ("inf-position", "wet", _value("atoms", 3, 50, "x", "inf", "= inf: must lie inside the box along x"), [], True),
    ("nan-position-periodic-y", "wet", _value("atoms", 3, 50, "y", "nan", "= nan: must be finite"), [], False),
    ("position-outside-box", "wet", _outside_z, [], True),
    ("negative-radius", "wet", _value("atoms", 2, 500, "radius", "-0.0011", "= -0.0011: must be finite and > 0"), [], False),
    ("zero-radius", "wet", _value("atoms", 2, 500, "radius", "0", "= 0.0: must be finite and > 0"), [], False),
    ("negative-mass", "wet", _value("atoms", 4, 10, "mass", "-1e-05", "= -1e-05: must be finite and > 0"), [], True),
    ("zero-mass", "wet", _value("atoms", 4, 10, "mass", "0", "= 0.0: must be finite and > 0"), [], True),
    ("inf-vx", "wet", _value("atoms", 3, 7, "vx", "inf", "= inf: must be finite"), [], True),
    ("nan-velocity", "wet", _value("atoms", 5, 11, "vy", "nan", "= nan: must be finite"), [], False),
    ("zero-atoms", "wet", _zero_atoms, [], True),
    ("empty-atoms-file", "wet", _empty("atoms", 2), [], True),
    ("empty-bridges-file", "wet", _empty("bridges", 3), [], False),
    ("empty-first-file", "wet", _empty("atoms", 0), [], False),
    ("file-cut-short-in-the-middle", "wet", _cut_short, [], True),
    ("liquid-column-missing-later", "wet", _drop_film_column, [], False),
    ("xlim-outside-the-particles", "wet", _none, ["--xlim", "1,2"], True),
    ("zlim-above-the-particles", "wet", _none, ["--zlim", "0.5,0.6"], False),
    ("types-none-present", "wet", _none, ["--types", "9"], False),
    ("nan-xlim", "wet", _none, ["--xlim", "nan,0.01"], False),
    ("inf-width", "wet", _none, ["--width", "inf"], False),
    ("nan-position-dry", "dry", _value("atoms", 3, 60, "x", "nan", "= nan: must lie inside the box along x"), [], True),
    ("negative-radius-dry", "dry", _value("atoms", 1, 60, "radius", "-1", "= -1.0: must be finite and > 0"), [], False),
]
EXPECT_OPTION = {"xlim-outside-the-particles": ["no particle centre lies in the grid x [1, 2]", "--xlim"],
                 "zlim-above-the-particles": ["no particle centre lies in the grid", "z [0.5, 0.6]"],
                 "types-none-present": ["no atom of types 9"],
                 "nan-xlim": ["--xlim must be two finite numbers"],
                 "inf-width": ["--width must be finite"]}


def cg(*args, timeout=300):
    return subprocess.run(CLI + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def _assert_refused(p, expect, out_dir, before):
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("wetshear cg: error: "), lines[0]
    for part in expect:
        assert part in lines[0], (part, lines[0])
    after = {f.name: f.read_bytes() for f in out_dir.iterdir()}
    assert after == before  # nothing created (no .h5, .xdmf or temporary file), nothing changed


@pytest.mark.parametrize("name,folder,edit,options,existing", CASES, ids=[c[0] for c in CASES])
def test_bad_dump_is_refused(base, tmp_path, name, folder, edit, options, existing):
    d = tmp_path / "dumps"
    shutil.copytree(base / folder, d)
    expect = edit(d) + EXPECT_OPTION.get(name, [])
    assert expect, name
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "fields.h5"
    if existing:
        out.write_bytes(b"an earlier result that must survive")
    before = {f.name: f.read_bytes() for f in out_dir.iterdir()}
    bridges = ["--bridges", d / "bridges.*.txt"] if folder == "wet" else []
    p = cg("--atoms", d / "atoms.*.txt", *bridges, "--out", out, "--grid", "60,20", "--window", "2",
           "--no-progress", *options)
    _assert_refused(p, expect, out_dir, before)


def test_run_dir_and_atoms_are_conflicting_sources(tiny_run, base, tmp_path):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    cg_dir = tiny_run / "cg"
    run_before = {f.name: f.stat().st_mtime_ns for f in cg_dir.iterdir()} if cg_dir.exists() else {}
    for extra in (["--atoms", base / "dry" / "atoms.*.txt"], ["--bridges", base / "wet" / "bridges.*.txt"]):
        p = cg(tiny_run, *extra, "--out", out_dir / "fields.h5", "--no-progress")
        _assert_refused(p, [f"give RUN_DIR ({tiny_run}) or --atoms/--bridges, not both"], out_dir, {})
    run_after = {f.name: f.stat().st_mtime_ns for f in cg_dir.iterdir()} if cg_dir.exists() else {}
    assert run_after == run_before


def test_good_and_dry_copies_pass_and_say_what_liquid_they_hold(base, tmp_path):
    """The untouched copies go through; the summary compares int Q with the dumps' liquid,
    and a dry dump (no liquid columns) is allowed but said so, in the text and in fields.h5."""
    wet = tmp_path / "wet.h5"
    p = cg("--atoms", base / "wet" / "atoms.*.txt", "--bridges", base / "wet" / "bridges.*.txt", "--out", wet,
           "--grid", "60,20", "--window", "2", "--no-progress")
    assert p.returncode == 0, p.stderr
    m = re.search(r"\|int Q - liquid\| / liquid = (\S+) \(liquid from the dumps' "
                  r"f_liquidFilmVolume, f_liquidBridgeShare, bridges; (\S+) % of it in the grid\)", p.stdout)
    assert m, p.stdout
    assert float(m.group(1)) < 1e-12 and float(m.group(2)) == 100.0
    with h5py.File(wet) as h5:
        assert json.loads(h5.attrs["liquid_columns"]) == list(LIQUID)
        q_int, liquid = h5["scalars"]["Q_integral"][()], h5["scalars"]["liquid_in_domain"][()]
        assert np.all(liquid > 0)
        np.testing.assert_allclose(q_int, liquid, rtol=1e-12)
    dry = tmp_path / "dry.h5"
    p = cg("--atoms", base / "dry" / "atoms.*.txt", "--out", dry, "--grid", "60,20", "--window", "2",
           "--no-progress", "--json")
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    assert summary["liquid_columns"] == [] and summary["liquid_in_grid_fraction"] is None
    assert summary["Q_integral_rel_error"] == 0.0 and summary["liquid_total"] == 0.0
    p = cg("--atoms", base / "dry" / "atoms.*.txt", "--out", dry, "--grid", "60,20", "--no-progress")
    assert p.returncode == 0 and "no liquid columns (f_liquidFilmVolume, f_liquidBridgeShare absent)" in p.stdout
    with h5py.File(dry) as h5:
        assert json.loads(h5.attrs["liquid_columns"]) == []
        assert np.all(h5["Q"][()] == 0.0) and np.all(h5["solid_fraction"][()].max(axis=(1, 2)) > 0.3)


@pytest.mark.parametrize("q_int,liquid,total,message", [
    (math.nan, 1e-8, 1e-8, "non-finite value reached the fields"),
    (1e-8, math.nan, 1e-8, "non-finite value reached the fields"),
    (1e-8, 1e-8, math.inf, "non-finite value reached the fields"),
    (0.0, 1e-8, 1e-8, "one is zero, the other is not"),
    (1e-8, 0.0, 0.0, "one is zero, the other is not"),
    (0.0, 0.0, 1e-8, "one is zero, the other is not"),      # none of the dumps' liquid in the grid
    (1.1e-8, 1e-8, 1e-8, "differ by 1.00e-01"),
])
def test_conservation_check_fails_loudly(q_int, liquid, total, message):
    with pytest.raises(DumpFormatError, match=re.escape(message)) as err:
        conservation_error(q_int, liquid, "atoms.5.txt: window 0", total=total)
    assert str(err.value).startswith("atoms.5.txt: window 0: integral of Q = ")


def test_conservation_check_passes_exact_and_dry_windows():
    assert conservation_error(1e-8 * (1 + 1e-12), 1e-8, "w", total=2e-8) == pytest.approx(1e-12, rel=1e-3)
    assert conservation_error(0.0, 0.0, "w", total=0.0) == 0.0
