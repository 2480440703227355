# SPDX-License-Identifier: GPL-2.0-or-later
"""Issue 29 (reliability, round 3): data that gave silently wrong results, a full disk, allocations
that cannot fit, damaged fields and records.  Each case ends in one line `wetshear CMD: error: ...`
naming the file, snapshot, field or option, exit code 2 and nothing written, or in a correct result.

The dumps are the real LIGGGHTS dumps of the session's tiny run (tests/conftest.py, `tiny_run`),
copied and damaged per test; the mixed-run cases take snapshots of the same scene run with seed 2
(made once per session).  Classes:

- dumps (item 3): lost atoms, two runs in one window, duplicated bridge rows, bridge volumes that
  disagree with the shares, atoms and bridges of different runs, a misspelt --film-column;
- fields.h5 and forecast.json (items 3 and 10): a reversed or uneven axis, negative Q, Q as text, a
  window of 0, a forecast trade holding only `x_c_error` and `cost`;
- a full disk (item 8): `wetshear cg` on a small tmpfs and under a file size limit;
- memory (item 9): --until, --bootstrap and --max-paper-steps estimated before the work.
"""
from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from bad_input import refused, snapshot  # noqa: E402
from workflow import layout  # noqa: E402
from workflow.cli.main import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "workflow.cli"]
pytestmark = pytest.mark.dem


def _cli(argv, root: Path, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + [str(a) for a in argv], cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "WETSHEAR_RUNS": str(root)}, **kw)


@pytest.fixture(scope="session")
def tiny_done(tiny_run, tmp_path_factory):
    """A copy of the session's tiny run with its fields, fit, calibration (field estimator) and
    calibrated continuum runs, made once; tests copy what they damage."""
    root = tmp_path_factory.mktemp("reliability")
    shutil.copytree(layout.dem_dir(tiny_run), root / "tiny" / "dem")
    for argv in (["cg", "tiny", "--no-progress"], ["fit", "tiny"],
                 ["calibrate", "tiny", "--estimators", "field", "--bootstrap", "20"], ["continuum", "tiny"]):
        p = _cli(argv, root)
        assert p.returncode == 0, (argv, p.stdout[-2000:], p.stderr[-2000:])
    return root / "tiny"


@pytest.fixture(scope="session")
def tiny_seed2(runs_root, liggghts, plugin_lib):
    """The tiny scene with insertion seed 2 (runs/tiny-s2 of the session's runs root), run once."""
    run = runs_root / "tiny-s2"
    if not layout.dem_complete(run).exists():
        p = _cli(["dem", "run", "tiny", "--seed", "2", "--np", "1"], runs_root)
        assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return run


def _steps(run: Path) -> list[int]:
    return json.loads(layout.run_json(run).read_text())["dump_steps"]


def _dump(run: Path, kind: str, step: int) -> Path:
    return layout.dumps_dir(run) / f"{kind}.{step}.txt"


def _edit_rows(path: Path, fn) -> None:
    """Apply fn to the data rows (lists of str) of a one-snapshot dump; the header count follows."""
    lines = path.read_text().splitlines()
    head, rows = lines[:9], [ln.split() for ln in lines[9:]]
    rows = fn(rows)
    head[3] = str(len(rows))
    path.write_text("\n".join(head + [" ".join(r) for r in rows]) + "\n")


# ---- the dumps (item 3) --------------------------------------------------------------------------
# each damage edits a copy of the run (and may take the seed-2 run's snapshots); returns the extra
# options and the words the error line must hold
def lost_atoms(run, s2):
    """11 rows missing from one snapshot (header adjusted), their bridges too: only the count tells."""
    s = _steps(run)[4]
    gone = set()

    def drop(rows):
        gone.update(r[0] for r in rows[-11:])
        return rows[:-11]
    _edit_rows(_dump(run, "atoms", s), drop)
    _edit_rows(_dump(run, "bridges", s), lambda rows: [r for r in rows if str(int(float(r[6]))) not in gone
                                                       and str(int(float(r[7]))) not in gone])
    n = json.loads(layout.dem_complete(run).read_text())["atoms"]
    return [], [f"atoms.{s}.txt: snapshot at timestep {s}", f"holds {n - 11} atoms", f"has {n}"]


def mixed_seeds(run, s2):
    """One snapshot (atoms and bridges) of the seed-2 run in the middle of a window of seed 1."""
    s = _steps(run)[7]
    for kind in ("atoms", "bridges"):
        shutil.copy(_dump(s2, kind, s), _dump(run, kind, s))
    return [], [f"atoms.{s}.txt: snapshot at timestep {s}", "total liquid", "a run conserves its liquid"]


def duplicated_bridge_rows(run, s2):
    s = _steps(run)[6]
    _edit_rows(_dump(run, "bridges", s), lambda rows: rows + rows[100:103])
    return [], [f"bridges.{s}.txt: snapshot at timestep {s}", "is listed again", "3 duplicated rows"]


def volumes_below_the_shares(run, s2):
    """20 bridge volumes halved: the shares hold more than half their bridges."""
    s = _steps(run)[6]

    def halve(rows):
        wet = [r for r in rows if float(r[9]) > 0][:20]
        for r in wet:
            r[9] = repr(float(r[9]) * 0.5)
        return rows
    _edit_rows(_dump(run, "bridges", s), halve)
    return [], [f"bridges.{s}.txt: snapshot at timestep {s}", "bridge volumes disagree with the atoms' shares",
                "no wall bridges"]


def bridges_of_another_run(run, s2):
    s = _steps(run)[6]
    shutil.copy(_dump(s2, "bridges", s), _dump(run, "bridges", s))
    return [], [f"bridges.{s}.txt: snapshot at timestep {s}", "share smaller than half its pair bridges",
                "do not belong to these atoms"]


def misspelt_film_column(run, s2):
    return ["--film-column", "f_liquidFilmVolum"], ["no column f_liquidFilmVolum"]


#: the damage -> the ways of reading the dumps that must refuse it: "run" `cg RUN`, "glob" `cg --atoms`
#: of the run's dump folder, "plain" `cg --atoms` of a copy in a folder of no run (dumps of unknown
#: origin: their liquid may change, and shares beyond half the bridges may be wall bridges, so the
#: two cases that only the run can tell are refused with the run only)
DAMAGE = {lost_atoms: ("run", "glob", "plain"), mixed_seeds: ("run", "glob"),
          duplicated_bridge_rows: ("run", "glob", "plain"), volumes_below_the_shares: ("run", "glob"),
          bridges_of_another_run: ("run", "glob", "plain"), misspelt_film_column: ("run", "glob", "plain")}
CASES = [(d, m) for d, modes in DAMAGE.items() for m in modes]


@pytest.fixture()
def dem_copy(tiny_done, tmp_path, monkeypatch):
    """A private copy of the tiny run's dem folder (runs/tiny under tmp_path)."""
    root = tmp_path / "runs"
    shutil.copytree(layout.dem_dir(tiny_done), root / "tiny" / "dem")
    monkeypatch.setenv("WETSHEAR_RUNS", str(root))
    return root / "tiny"


def _cg_argv(run: Path, mode: str, tmp_path: Path) -> tuple[list, Path]:
    """The cg command of a mode, and the file it would write."""
    if mode == "run":
        return ["cg", run, "--no-progress"], layout.cg_file(run)
    src = layout.dumps_dir(run)
    if mode == "plain":
        src = tmp_path / "plain"
        shutil.copytree(layout.dumps_dir(run), src, ignore=shutil.ignore_patterns("burst"))
    out = tmp_path / "out" / "fields.h5"
    return ["cg", "--atoms", src / "atoms.*.txt", "--bridges", src / "bridges.*.txt", "--out", out, "--no-progress"], out


@pytest.mark.parametrize("damage,mode", CASES, ids=[f"{d.__name__}-{m}" for d, m in CASES])
def test_damaged_dumps_are_refused_naming_the_snapshot(dem_copy, tiny_seed2, tmp_path, capsys, damage, mode):
    extra, words = damage(dem_copy, tiny_seed2)
    argv, out = _cg_argv(dem_copy, mode, tmp_path)
    refused(capsys, argv + extra, words, layout.dem_dir(dem_copy))
    assert not out.exists() and not out.with_suffix(".xdmf").exists()
    assert not list(out.parent.glob(".*.tmp")) if out.parent.exists() else True


@pytest.mark.parametrize("mode", ["run", "glob", "plain"])
def test_the_undamaged_dumps_coarse_grain_in_every_mode(dem_copy, tmp_path, capsys, mode):
    """No false alarm: the shares equal half the bridges to 1e-9, one row per contact, every
    snapshot has the run's atoms and liquid."""
    argv, out = _cg_argv(dem_copy, mode, tmp_path)
    assert main([str(a) for a in argv]) == 0, capsys.readouterr().err
    with h5py.File(out) as f:
        rj = json.loads(layout.run_json(dem_copy).read_text())
        np.testing.assert_allclose(f["scalars/liquid_total"][()], rj["Q0"] * rj["L"] * rj["L_y"] * rj["H_bed"],
                                   rtol=1e-12)
        assert np.all(np.abs(f["scalars/wall_bridge_total"][()]) < 1e-9 * f["scalars/share_total"][()].max())


def test_types_keep_the_halves_of_the_other_types_bridges(dem_copy, capsys):
    """--types 1 (the free particles): their bridges to the glued ones are left out and their halves
    stay in the shares, so a share is more than half its kept bridges: no false alarm."""
    assert main(["cg", str(dem_copy), "--no-progress", "--types", "1"]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("option,value,words", [("--window", "999999999999999999999", "--window must be <= 2147483647"),
                                               ("--types", "1,999999999999999999999", "--types must be atom types")])
def test_out_of_range_integers_are_refused(dem_copy, capsys, option, value, words):
    """Values beyond what LIGGGHTS and an HDF5 attribute hold (a traceback before)."""
    refused(capsys, ["cg", dem_copy, "--no-progress", option, value], [words], layout.dem_dir(dem_copy))


def test_open_system_lifts_the_atom_count(dem_copy, tmp_path, capsys):
    """--open-system: dumps whose atoms may change (a pouring): the lost atoms are then fields."""
    lost_atoms(dem_copy, None)
    argv, out = _cg_argv(dem_copy, "plain", tmp_path)
    assert main([str(a) for a in argv] + ["--open-system"]) == 0, capsys.readouterr().err
    with h5py.File(out) as f:
        assert f["scalars/n_atoms"][()].min() < json.loads(layout.dem_complete(dem_copy).read_text())["atoms"]
    refused(capsys, ["cg", dem_copy, "--open-system"], ["--open-system", "checked against the run"])


def test_plain_dumps_of_two_runs_report_the_liquid_change(dem_copy, tiny_seed2, tmp_path, capsys):
    """Dumps of no known run may change their liquid (another liquid model): not refused, but the
    summary line says by how much."""
    mixed_seeds(dem_copy, tiny_seed2)
    argv, out = _cg_argv(dem_copy, "plain", tmp_path)
    assert main([str(a) for a in argv]) == 0
    assert "the total liquid changes by up to" in capsys.readouterr().out


def test_a_dump_with_one_liquid_column_is_refused(dem_copy, tmp_path, capsys):
    """The film column dropped from every snapshot: the film liquid would be read as zero."""
    for p in layout.dumps_dir(dem_copy).glob("atoms.*.txt"):
        lines = p.read_text().splitlines()
        names = lines[8].split()[2:]
        k = names.index("f_liquidFilmVolume")
        lines[8] = "ITEM: ATOMS " + " ".join(n for i, n in enumerate(names) if i != k)
        lines[9:] = [" ".join(t for i, t in enumerate(row.split()) if i != k) for row in lines[9:]]
        p.write_text("\n".join(lines) + "\n")
    argv, out = _cg_argv(dem_copy, "plain", tmp_path)
    refused(capsys, argv, ["has the liquid column f_liquidBridgeShare but no f_liquidFilmVolume",
                           "--film-column none"])
    assert main([str(a) for a in argv] + ["--film-column", "none"]) == 0     # said so: no films


# ---- fields.h5 and forecast.json (items 3 and 10) ---------------------------------------------------
@pytest.fixture()
def run_copy(tiny_done, tmp_path, monkeypatch):
    """A copy of the finished tiny run (run.json, complete.json, cg/, calibrate/, continuum/)."""
    root = tmp_path / "runs"
    run = root / "tiny"
    (run / "dem").mkdir(parents=True)
    for f in (layout.run_json(tiny_done), layout.dem_complete(tiny_done)):
        shutil.copy(f, run / "dem" / f.name)
    for d in ("cg", "calibrate", "continuum"):
        shutil.copytree(tiny_done / d, run / d)
    monkeypatch.setenv("WETSHEAR_RUNS", str(root))
    return run


def reversed_x(f):
    f["x"][...] = f["x"][()][::-1]
    return ["dataset x is not increasing", "reversed"]


def uneven_z(f):
    z = f["z"][()]
    z[5] += 0.3 * (z[6] - z[5])
    f["z"][...] = z
    return ["dataset z is not evenly spaced", "cell 5"]


def negative_Q(f):
    f["Q"][...] = -f["Q"][()]
    return ["dataset Q is negative", "window 0"]


def Q_as_text(f):
    q = f["Q"][()]
    del f["Q"]
    f.create_dataset("Q", data=q.astype("S12"))
    return ["dataset Q holds values of type |S12", "not numbers"]


def window_zero(f):
    f.attrs["window"] = 0
    return ["attribute window = 0", "integer >= 1"]


FIELDS_DAMAGE = [reversed_x, uneven_z, negative_Q, Q_as_text, window_zero]


@pytest.mark.parametrize("damage", FIELDS_DAMAGE, ids=[d.__name__ for d in FIELDS_DAMAGE])
@pytest.mark.parametrize("command", [["calibrate", "tiny", "--estimators", "field", "--bootstrap", "0"],
                                     ["forecast", "tiny", "--calibrate-until", "3"]], ids=["calibrate", "forecast"])
def test_damaged_fields_are_refused_naming_the_dataset(run_copy, capsys, damage, command):
    with h5py.File(layout.cg_file(run_copy), "r+") as f:
        words = damage(f)
    refused(capsys, command, [str(layout.cg_file(run_copy))] + words, run_copy)


@pytest.mark.parametrize("damage", [reversed_x, Q_as_text, window_zero], ids=lambda d: d.__name__)
def test_fit_refuses_damaged_fields(run_copy, capsys, damage):
    with h5py.File(layout.cg_file(run_copy), "r+") as f:
        words = damage(f)
    refused(capsys, ["fit", "tiny"], words, run_copy)


@pytest.fixture()
def thin_trade(run_copy):
    """A forecast.json holding only x_c_error and cost (no cross_seed, no figure, ...)."""
    f = layout.forecast_trade_file(run_copy)
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps({"x_c_error": {"field": {"3": 0.05}},
                             "cost": {"3": {"tiny": {"particle_steps": 1e8, "wall_s": 30.0, "shear_s": 3.0}}}}))
    return f


def test_predict_refuses_a_thin_forecast_trade(thin_trade, capsys):
    for arg in (thin_trade, "tiny"):
        refused(capsys, ["predict", "--quantity", "forecast", "--tolerance", "0.1", arg],
                ["field 'cross_seed' missing", "not a forecast trade"])
    refused(capsys, ["predict", "--quantity", "forecast", "--tolerance", "0.1", thin_trade,
                     ROOT / "validation" / "paper72" / "forecast.json"], ["field 'cross_seed' missing"])


def test_report_refuses_a_thin_forecast_trade(run_copy, thin_trade, capsys):
    refused(capsys, ["report", "tiny"], ["forecast.json of tiny", "field 'cross_seed' missing"])
    assert not (layout.report_dir(run_copy) / "index.html").exists()
    assert not (layout.report_dir(run_copy) / "metrics.json").exists()


def test_the_shipped_forecast_trades_pass_the_check():
    from workflow.analysis.predict import check_trade
    for f in sorted((ROOT / "validation").glob("*/forecast.json")):
        check_trade(json.loads(f.read_text()), str(f), report=True)


# ---- a full disk (item 8) ---------------------------------------------------------------------------
def _only_line(p: subprocess.CompletedProcess) -> str:
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, (p.returncode, p.stderr[-3000:])
    assert lines[0].startswith("wetshear cg: error: ")
    return lines[0]


def test_cg_on_a_full_disk(tiny_done, tmp_path):
    """The runs root on a tmpfs that holds the run's dem folder and 2 MB more: refused before the
    work from the fields' size, and with --compress (size not known in advance) at the first write
    that fails; one line, no crash, nothing left but the (empty) cg folder."""
    mnt = tmp_path / "full"
    mnt.mkdir()
    dem_mb = sum(p.stat().st_size for p in layout.dem_dir(tiny_done).rglob("*") if p.is_file()) / 2 ** 20
    size = int(dem_mb) + 4
    m = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}m", "tmpfs", str(mnt)], capture_output=True, text=True)
    if m.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({m.stderr.strip()[:200]}); the file-size-limit test covers the writes")
    try:
        run = mnt / "runs" / "tiny"
        shutil.copytree(layout.dem_dir(tiny_done), run / "dem")
        filler = mnt / "filler"                        # leave 2 MB
        free = shutil.disk_usage(mnt).free
        filler.write_bytes(b"\0" * max(free - (2 << 20), 0))
        before = snapshot(run / "dem")
        line = _only_line(_cli(["cg", "tiny", "--no-progress"], mnt / "runs"))
        windows = -(-len(list(layout.dumps_dir(run).glob("atoms.*.txt"))) // 5)      # window 5, 400 x 100 cells
        assert f"the fields need at least {windows * 10 * 400 * 100 * 8 / 1e6:.3g} MB" in line and "MB free" in line, line
        line = _only_line(_cli(["cg", "tiny", "--no-progress", "--compress"], mnt / "runs"))
        assert "cg/fields.h5: cannot write the fields (No space left on device); nothing was written" in line, line
        assert snapshot(run / "dem") == before
        assert not [p for p in layout.cg_dir(run).iterdir() if not p.name.endswith(".lock")]
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_cg_under_a_file_size_limit(dem_copy):
    """RLIMIT_FSIZE of 2 MB (any user, any machine): the write fails (EFBIG) half way; one line."""
    lim = 2 << 20
    p = _cli(["cg", "tiny", "--no-progress"], dem_copy.parent,
             preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (lim, lim)))
    line = _only_line(p)
    assert "cg/fields.h5: cannot write the fields (File too large)" in line, line
    assert not [p for p in layout.cg_dir(dem_copy).iterdir() if not p.name.endswith(".lock")]


# ---- memory estimated before the allocation (item 9) ----------------------------------------------
@pytest.fixture()
def eight_gb(monkeypatch):
    """The memory a machine of 8 GB has free, whatever this one has."""
    import workflow.memory
    monkeypatch.setattr(workflow.memory, "available_memory", lambda: 8e9)


@pytest.mark.parametrize("argv,words", [
    (["forecast", "tiny", "--calibrate-until", "3", "--until", "1e300"], ["--until 1e+300", "output times past t*",
                                                                            "give an earlier --until"]),
    (["forecast", "tiny", "--calibrate-until", "3", "--until", "1e5"], ["--until 100000", "of memory"]),
    (["forecast", "tiny", "--calibrate-until", "3", "--bootstrap", "1000000000"], ["--bootstrap 1000000000",
                                                                                     "give fewer samples"]),
    (["calibrate", "tiny", "--bootstrap", "1000000000"], ["--bootstrap 1000000000", "of memory"]),
    (["calibrate", "tiny", "--bootstrap", "999999999999999999999"], ["--bootstrap 999999999999999999999"]),
    (["study", "tiny", "--max-paper-steps", "1000000000000"], ["--max-paper-steps must lie in 0 .. 10,000,000"]),
], ids=["until-1e300", "until-1e5", "forecast-bootstrap", "calibrate-bootstrap", "calibrate-bootstrap-huge",
        "study-paper-steps"])
def test_allocations_that_cannot_fit_are_refused_first(run_copy, eight_gb, capsys, argv, words):
    refused(capsys, argv, words, run_copy)


def test_a_bootstrap_that_fits_runs(run_copy, capsys):
    """The estimate is not a bound on sensible values: 2,000 samples calibrate as before."""
    assert main(["calibrate", "tiny", "--estimators", "field", "--bootstrap", "2000"]) == 0, capsys.readouterr().err
    cal = json.loads(layout.calibration_file(run_copy).read_text())
    assert cal["estimators"]["field"]["fit"]["bootstrap_samples"] == 2000
