# SPDX-License-Identifier: GPL-2.0-or-later
"""Paths, folders and processes a run does not own (issue 29, items 1, 2, 8, 10, 11).

Each hostile case ends in one line, exit 2, with nothing outside a run read, written or removed:

- a runs root among sources (this checkout, any git work tree) is refused, and `dem run --force`
  deletes only the files its state.json lists (a real run lists every file it writes);
- `cg RUN` reads only the run's own regular dump files (no link out of the run, no pipe);
- a symbolic-link loop and a 300-character RUN are one line in every command that resolves RUN;
- a runs root LIGGGHTS cannot take (not ASCII, 4,081 characters) is refused by `--check`;
- a `dem run` killed with SIGKILL takes its mpirun and LIGGGHTS with it, and a lock held by
  orphans names them; a sweep whose run is still held by another process says which;
- a run folder with any characters in its name works in every command; a full disk when the lock
  writes its PID is one line.

The real DEM runs use the small scene of tests/dem/test_run_lock.py (7 chunks of 0.1 s, SMALL).
"""
from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from bad_input import env_runs, refused, snapshot  # noqa: E402
from workflow import layout, locks  # noqa: E402
from workflow.errors import UserError  # noqa: E402
from workflow.reference.rederive import stage_run  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
REF = ROOT / "validation" / "paper72"
WETSHEAR = [sys.executable, "-m", "workflow.cli"]
TINY = ROOT / "dem_inputs" / "scenes" / "tiny.toml"
#: the small scene of tests/dem/test_run_lock.py (the tiny scene's particles and contacts in a
#: 10 x 3 x 4 d_p cell, 7 chunks of 0.1 s), set key by key whatever tiny.toml's values are
SMALL = {"width_dp": "10", "periodic_length_dp": "3", "fill_height_dp": "4", "timestep_fraction_tc": "0.2",
         "fill_duration_s": "0.09", "settle_duration_s": "0.09", "shear_duration_s": "0.49",
         "dump_interval_s": "0.1", "checkpoint_interval_s": "0.1", "burst_duration_s": "0.0"}


def small_scene(path: Path, **values) -> Path:
    import re

    text = TINY.read_text()
    for key, value in {**SMALL, **values}.items():
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        assert n == 1, key
    path.write_text(text)
    return path


def _ws(args, runs: Path, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(WETSHEAR + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "WETSHEAR_RUNS": str(runs)}, timeout=kw.pop("timeout", 900), **kw)


def _listed(run: Path) -> set[str]:
    return set(json.loads(layout.state_file(run).read_text())["files"])


def _files(dem: Path) -> set[str]:
    return {p.relative_to(dem).as_posix() for p in dem.rglob("*") if p.is_file() or p.is_symlink()}


@pytest.fixture(scope="module")
def small_run(tmp_path_factory, liggghts, plugin_lib):
    """A complete run of the small scene (runs/small), made once for this module."""
    where = tmp_path_factory.mktemp("small")
    scene = small_scene(where / "small.toml")
    r = _ws(["dem", "run", scene, "--np", "1"], where / "runs")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return where / "runs" / "small"


@pytest.fixture
def staged(tmp_path, monkeypatch):
    root = env_runs(monkeypatch, tmp_path / "runs")
    files = {n: REF / n for n in layout.reference_files(Path("x")) if n != "metrics.json"}
    return root, stage_run(root, "paper72", files)


# ---- item 1: a folder that is not a run is never cleared as one -----------------------------------

def test_runs_root_among_sources_is_refused(capsys, tmp_path, monkeypatch):
    """WETSHEAR_RUNS = the checkout and a scene named "workflow": its dem/ is workflow/dem/, the
    sources of the DEM runner.  --check, a run and --force refuse the runs root; nothing changes."""
    scene = tmp_path / "workflow.toml"
    scene.write_text(TINY.read_text())
    sources = ROOT / "workflow" / "dem"
    before = snapshot(sources)
    for root in (ROOT, ROOT / "runs" / ".." / "dem_inputs"):
        monkeypatch.setenv("WETSHEAR_RUNS", str(root))
        for flags in (["--check"], [], ["--force"]):
            refused(capsys, ["dem", "run", scene, "--np", "1", *flags], ["git work tree", str(ROOT)], tmp_path)
    assert snapshot(sources) == before
    repo = tmp_path / "project"
    (repo / ".git").mkdir(parents=True)      # any other git work tree
    monkeypatch.setenv("WETSHEAR_RUNS", str(repo / "data" / "runs"))
    refused(capsys, ["dem", "run", scene, "--check"], ["git work tree", str(repo)], tmp_path)
    refused(capsys, ["report", "tiny"], ["git work tree"], tmp_path)
    assert not (repo / "data").exists()
    for ok in (ROOT / "runs", ROOT / "runs" / "x-sweep"):   # the checkout's own runs/ (and the sweeps' roots in it)
        monkeypatch.setenv("WETSHEAR_RUNS", str(ok))
        assert layout.run_dir("tiny") == ok / "tiny"


def test_force_deletes_only_what_the_state_lists(capsys, tmp_path, monkeypatch):
    from workflow.dem import runner
    from workflow.dem.scene import load_scene

    root = env_runs(monkeypatch, tmp_path / "runs")
    scene = small_scene(tmp_path / "small.toml")
    dem = root / "small" / "dem"
    (dem / "sub").mkdir(parents=True)        # a folder no run made: sources, notes
    (dem / "runner.py").write_text("print('source')\n")
    (dem / "sub" / "notes.txt").write_text("mine")
    kept = snapshot(dem)
    refused(capsys, ["dem", "run", scene, "--np", "1", "--force"], ["no runner state", "state.json"], tmp_path)
    refused(capsys, ["dem", "run", scene, "--np", "1"], ["no state.json", "--force deletes only"], tmp_path)
    assert snapshot(dem) == kept
    shutil.rmtree(dem)

    run, state = runner.prepare_run_dir(load_scene(str(scene)), resume=False, force=False)
    listed = _listed(run)
    assert {"state.json", "glued.liggghts", "restarts/chunk.006.restart", "dumps/atoms.5040.txt",
            "dumps/bridges.1440.txt"} <= listed
    for f in ("dumps/atoms.1440.txt", "logs/chunk.000.log", "restarts/chunk.000.restart"):
        (dem / f).write_text("of the run")
    (dem / "restart_forced_liggghts_720.data").write_text("LIGGGHTS stopped by a signal")
    (dem / "dumps" / "mine.txt").write_text("the user's")
    kept = snapshot(dem)
    refused(capsys, ["dem", "run", scene, "--np", "1", "--force"], ["dumps/mine.txt", "not a file of the run"],
            tmp_path)
    assert snapshot(dem) == kept
    (dem / "dumps" / "mine.txt").unlink()
    (dem / "thermo" / ".chunk.003.txt.abcd1234.tmp").write_text("a killed writer's temporary")
    lock = locks.lock(layout.lock_file(run, "dem"), "test")
    try:
        runner._clear_dem(run)
        assert sorted(p.name for p in dem.iterdir()) == [".dem.lock"]
    finally:
        lock.release()


@pytest.mark.dem
def test_a_real_run_lists_every_file_it_writes(small_run, tmp_path, monkeypatch):
    from workflow.dem import runner

    run = env_runs(monkeypatch, tmp_path / "runs") / "small"
    shutil.copytree(small_run, run, symlinks=True)
    assert _files(layout.dem_dir(run)) <= _listed(run), _files(layout.dem_dir(run)) - _listed(run)
    runner._clear_dem(run)
    assert list(layout.dem_dir(run).iterdir()) == []


# ---- item 2: cg reads only the run's own regular files -----------------------------------------------

@pytest.mark.dem
def test_cg_reads_only_the_runs_own_regular_dumps(small_run, tmp_path, monkeypatch, capsys):
    root = env_runs(monkeypatch, tmp_path / "runs")
    run = root / "small"
    shutil.copytree(small_run, run, symlinks=True)
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET-LINE root:x:0:0\n")
    dumps = layout.dumps_dir(run)
    first = sorted(dumps.glob("atoms.*.txt"), key=lambda p: int(p.name.split(".")[1]))[0]
    saved = first.read_bytes()
    for make in (lambda p: p.symlink_to(secret), lambda p: p.symlink_to(dumps / "atoms.2160.txt"), os.mkfifo):
        first.unlink()
        make(first)
        line = refused(capsys, ["cg", "small", "--no-progress"], [first.name, "not a regular file"], tmp_path / "secret.txt")
        assert "SECRET" not in line
    first.unlink()
    first.write_bytes(saved)
    moved = tmp_path / "elsewhere"                    # dumps/ itself a link out of the run
    shutil.move(str(dumps), moved)
    dumps.symlink_to(moved, target_is_directory=True)
    refused(capsys, ["cg", "small", "--no-progress"], ["outside the run"], moved)
    fifo = tmp_path / "atoms.1.txt"                  # --atoms: a pipe is not read (it would wait forever)
    os.mkfifo(fifo)
    refused(capsys, ["cg", "--atoms", fifo, "--out", tmp_path / "f.h5"], ["not a regular file"], tmp_path / "secret.txt",
            tmp_path / "f.h5")


# ---- item 10: no traceback for a loop of links or a name too long ----------------------------------

RUN_COMMANDS = [["cg"], ["calibrate"], ["continuum"], ["study"], ["variants"], ["report"],
                ["predict", "--tolerance", "0.1"], ["render"], ["export", "RUN", "DEST"], ["dem-settings"]]


@pytest.mark.parametrize("argv", RUN_COMMANDS, ids=[c[0] for c in RUN_COMMANDS])
def test_loops_and_long_names_are_one_line(argv, capsys, tmp_path, monkeypatch):
    root = env_runs(monkeypatch, tmp_path / "runs")
    (root / "self").symlink_to(root / "self")
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")

    def call(run, words):
        args = [str(tmp_path / "dest") if a == "DEST" else a for a in argv]
        args = args[:1] + [run] + [a for a in args[1:] if a != "RUN"]
        refused(capsys, args, words, tmp_path)

    call("x" * 300, ["300 characters", "longer than the file system allows"])
    call("a/" + "x" * 300, ["not a run directory"])
    call(str(tmp_path / "loop1"), ["loop of symbolic links"])
    call("self", ["loop of symbolic links"])
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "loop1"))       # the runs root a loop
    call("tiny", ["loop of symbolic links", "the runs root"])


def test_a_runs_root_loop_is_one_line_in_dem_and_sweep(capsys, tmp_path, monkeypatch):
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path / "loop1"))
    for argv in (["dem", "run", "tiny", "--check"], ["dem", "run", "tiny", "--np", "1"],
                 ["sweep", "tiny", "--vary", "friction=0.3,0.4", "--seeds", "1", "--dem-only"]):
        refused(capsys, argv, ["loop of symbolic links"], tmp_path)


# ---- item 11: clear messages ---------------------------------------------------------------------------

def test_runs_root_liggghts_cannot_take_is_refused_by_the_check(capsys, tmp_path, monkeypatch):
    for root, words in ((tmp_path / "r\u00fcns", ["'\u00fc'", "ASCII"]),
                        (tmp_path / "a\tb", ["white space"])):
        monkeypatch.setenv("WETSHEAR_RUNS", str(root))
        refused(capsys, ["dem", "run", "tiny", "--check"], words, tmp_path)
    long = str(tmp_path / "long")
    while len(long) < 4081:
        long += "/" + "d" * min(200, 4081 - len(long) - 1)
    monkeypatch.setenv("WETSHEAR_RUNS", long[:4081])
    refused(capsys, ["dem", "run", "tiny", "--check"], ["4081 bytes", "4095", "at most"], tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def _children(pid: int, name: str) -> list[int]:
    """The PIDs of the children of ``pid`` whose command is ``name``."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        if int(text[text.rindex(")") + 2:].split()[1]) == pid and text[text.index("(") + 1:text.rindex(")")] == name:
            out.append(int(stat.parent.name))
    return out


def _kill(group: int, pids: list[int]) -> None:
    """SIGKILL to the process group ``group`` and to ``pids`` (mpirun's ranks have their own group)."""
    for kill, pid in [(os.killpg, group)] + [(os.kill, p) for p in pids]:
        try:
            kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _alive(pid: int) -> bool:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return text[text.rindex(")") + 2] != "Z"


@pytest.mark.dem
def test_kill_9_of_dem_run_stops_its_mpirun(tmp_path, liggghts, plugin_lib):
    """SIGKILL to the runner alone, during a shear chunk of 3 s: mpirun and LIGGGHTS end before the
    chunk does (its checkpoint is never written), the lock is free, and --resume completes the run
    (the restart LIGGGHTS writes when a signal stops it removed), every file of it listed in state.json."""
    scene = small_scene(tmp_path / "small.toml", shear_duration_s="3.0", checkpoint_interval_s="3.0")
    runs = tmp_path / "runs"
    run = runs / "small"
    first = subprocess.Popen(WETSHEAR + ["dem", "run", str(scene), "--np", "1"], cwd=ROOT, start_new_session=True,
                             env={**os.environ, "WETSHEAR_RUNS": str(runs)}, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    lock = layout.lock_file(run, "dem")
    ranks = []
    try:
        t_end = time.monotonic() + 600
        while not (layout.chunk_log(run, 2).exists() and (mpirun := _children(first.pid, "mpirun"))
                   and (ranks := _children(mpirun[0], "liggghts"))):
            assert first.poll() is None and time.monotonic() < t_end, "the run ended before its shear chunk"
            time.sleep(0.02)
        first.kill()                                  # the runner only
        first.wait()
        t_end = time.monotonic() + 60
        while any(_alive(p) for p in mpirun + ranks) or locks.held_by(lock, "small") is not None:
            assert time.monotonic() < t_end, f"mpirun {mpirun} outlived its runner: {locks.held_by(lock, 'small')}"
            time.sleep(0.1)
    finally:
        _kill(first.pid, ranks)
    assert not layout.chunk_restart(run, 2).exists(), "LIGGGHTS ran its chunk to the end"
    r = _ws(["dem", "run", scene, "--np", "1", "--resume"], runs)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "resuming after chunk 1" in r.stdout, r.stdout[-2000:]
    assert _files(layout.dem_dir(run)) <= _listed(run)


def test_a_silent_mpirun_ends_with_its_runner(tmp_path):
    """The runner's mpirun, holding the lock, while its ranks print nothing (a LIGGGHTS that prints
    no thermo line for a while lives on after its runner's death until it writes to the closed
    pipe): SIGKILL to the runner ends mpirun and its rank at once (PR_SET_PDEATHSIG), and with
    them the lock."""
    lock = tmp_path / ".dem.lock"
    code = ("import os, subprocess, sys, time\nfrom pathlib import Path\nfrom workflow import locks\n"
            "from workflow.dem.runner import _dies_with_runner\nlk = locks.lock(Path(sys.argv[1]), 'x')\n"
            "p = subprocess.Popen(['mpirun', '-np', '1', '--bind-to', 'none', 'sleep', '120'], pass_fds=(lk.fd,),\n"
            "                     preexec_fn=_dies_with_runner(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
            "print(p.pid, flush=True)\ntime.sleep(120)\n")
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    runner = subprocess.Popen([sys.executable, "-c", code, str(lock)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    rank = []
    try:
        mpirun = int(runner.stdout.readline())
        t_end = time.monotonic() + 60
        while not _children(mpirun, "sleep"):       # the rank started
            assert time.monotonic() < t_end, "mpirun did not start its rank"
            time.sleep(0.05)
        rank = _children(mpirun, "sleep")
        runner.kill()
        runner.wait()
        t_end = time.monotonic() + 30
        while _alive(mpirun) or any(_alive(r) for r in rank) or locks.held_by(lock, "x") is not None:
            assert time.monotonic() < t_end, f"mpirun outlived its runner: {locks.held_by(lock, 'x')}"
            time.sleep(0.1)
    finally:
        _kill(runner.pid, rank)


def test_a_lock_held_by_orphans_names_them(tmp_path, capsys, monkeypatch):
    """A holder that ended while a child it started keeps the lock (a runner killed before
    PR_SET_PDEATHSIG existed): the message names the child, not only the dead PID."""
    root = env_runs(monkeypatch, tmp_path / "runs")
    scene = small_scene(tmp_path / "small.toml")
    lock = layout.lock_file(root / "small", "dem")
    code = ("import os, subprocess, sys\nfrom pathlib import Path\nfrom workflow import locks\n"
            "lk = locks.lock(Path(sys.argv[1]), 'x')\n"
            "p = subprocess.Popen(['sleep', '60'], pass_fds=(lk.fd,), stdout=subprocess.DEVNULL,\n"
            "                     stderr=subprocess.DEVNULL)\nprint(p.pid, flush=True)\nos._exit(0)\n")
    out = subprocess.run([sys.executable, "-c", code, str(lock)], cwd=ROOT, capture_output=True, text=True, timeout=60)
    child = int(out.stdout.split()[0])
    try:
        line = refused(capsys, ["dem", "run", scene, "--np", "1", "--resume"],
                       [f"PID {child} (sleep)", "has ended", f"kill {child}"], tmp_path / "small.toml")
        assert "in use by another process" not in line
    finally:
        os.kill(child, signal.SIGKILL)


def test_sweep_says_which_run_another_process_holds(tmp_path, monkeypatch):
    """A killed sweep's job still running: the next sweep stops before starting any job, naming it."""
    from workflow.sweep import jobs as jb

    sweep = env_runs(monkeypatch, tmp_path / "runs") / "tiny-sweep"
    job = jb.Job("tiny_friction-0.3", 1, tmp_path / "scene.toml")
    held = locks.lock(layout.lock_file(sweep / job.run_name, "dem"), "test")
    try:
        with pytest.raises(UserError) as exc:
            jb.run_jobs(sweep, [job], 1)
        msg = str(exc.value)
        assert job.run_name in msg and f"PID {os.getpid()}" in msg and "nothing was started" in msg, msg
        assert not (sweep / "logs").exists()
    finally:
        held.release()


def test_a_run_folder_with_any_name_works(staged, tmp_path, capsys):
    """`report DIR/<name with < and >>` used to be refused as a scene name while `fit` worked."""
    from workflow.cli.main import main

    root, run = staged
    odd = tmp_path / "elsewhere" / "<folder with < and >>"
    odd.parent.mkdir()
    shutil.move(str(run), odd)
    for argv in (["fit", odd], ["calibrate", odd, "--bootstrap", "0"], ["continuum", odd], ["report", odd]):
        capsys.readouterr()
        assert main([str(a) for a in argv]) == 0, capsys.readouterr().err
    assert layout.metrics_file(odd).is_file()


@pytest.mark.parametrize("argv", [["fit", "paper72"], ["calibrate", "paper72"], ["continuum", "paper72"],
                                  ["report", "paper72"], ["forecast", "paper72", "--calibrate-until", "10"]])
def test_a_full_disk_when_the_lock_writes_its_pid(argv, staged, capsys, monkeypatch):
    root, run = staged
    for f in (layout.calibrated_file(run), layout.dem_complete(run)):
        f.parent.mkdir(parents=True, exist_ok=True)
        f.touch(exist_ok=True)

    def full(fd, data, offset):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(locks.os, "pwrite", full)
    refused(capsys, argv, ["cannot write the lock file", "No space left on device"], root)
    assert not list(run.rglob(".*.lock"))
