# SPDX-License-Identifier: GPL-2.0-or-later
"""Regression tests of the classes the third hostile probe (tests/workflow/hostile_probe_r3.py)
found failing in the law, trial, grounds, closure and design code: each is one line with exit 2
(a UserError) and leaves nothing behind, or a correct result (docs/workflow.md, "One process per
run folder, bad input, output files").  Fast unit tests first; the ones that need a real run use
the session's tiny run (tests/conftest.py) as tests/workflow/test_laws_tiny.py does."""
from __future__ import annotations

import errno
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from workflow.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
WS = [sys.executable, "-m", "workflow.cli"]
RANGES = [{"parameter": "contact.friction", "lo": 0.3, "hi": 1.0, "log": True},
          {"parameter": "liquid.surface_tension_N_m", "lo": 0.01, "hi": 0.04, "log": True}]


# ---------------------------------------------------------------- --law auto: a broken laws.json

def _run_with_laws(tmp_path, content) -> Path:
    run = tmp_path / "r"
    (run / "laws").mkdir(parents=True)
    p = run / "laws" / "laws.json"
    if isinstance(content, bytes):
        p.write_bytes(content)
    elif content is not None:
        p.write_text(content)
    return run


@pytest.mark.parametrize("content", [
    "{", "", "[]", json.dumps({"selection": "paper"}), json.dumps({"selection": ["paper"]}),
    json.dumps({"selection": {"law": None, "reason": 5}}), json.dumps({"selection": {"law": "nope"}}),
    json.dumps({"selection": {"law": 5}}), json.dumps({"selection": {"law": ["paper"]}}),
    json.dumps({"selection": {"law": "../paper"}}), '{"selection": {"law": NaN}}', b"\xff\xfe{\x00",
])
def test_law_auto_with_a_broken_law_trial_is_one_line(tmp_path, content):
    from workflow.cli.law_args import law_from_args

    run = _run_with_laws(tmp_path, content)
    with pytest.raises(UserError, match="laws.json"):
        law_from_args(SimpleNamespace(law="auto", param=[]), run)


def test_law_auto_reads_only_a_regular_file_of_the_run(tmp_path):
    from workflow.cli.law_args import selected_law

    run = _run_with_laws(tmp_path, None)
    p = run / "laws" / "laws.json"
    os.mkfifo(p)                                     # a pipe: refused, not waited on
    with pytest.raises(UserError, match="not a regular file"):
        selected_law(run)
    p.unlink()
    secret = tmp_path / "secret.json"
    secret.write_text(json.dumps({"selection": {"law": "paper"}}))
    p.symlink_to(secret)                             # a link out of the run: not followed
    with pytest.raises(UserError, match="not a regular file"):
        selected_law(run)
    p.unlink()
    p.write_text(json.dumps({"selection": {"law": "immobile", "reason": "probe"}}))
    assert selected_law(run)[0] == "immobile"


# ---------------------------------------------------------------- closure.json: forged, damaged, one seed

def closure_doc() -> dict:
    """A small sealed closure (two keys, two targets) whose Gaussian processes predict."""
    from workflow.closure.record import SCHEMA, seal

    X = [[0.1, 0.2], [0.5, 0.5], [0.9, 0.7], [0.3, 0.8], [0.7, 0.1], [0.2, 0.6]]
    log_t = {"kind": "log", "theta": [0.0, 0.0, 0.0, math.log(0.01)], "X": X,
             "y": [-3.0 + 1.2 * u[0] for u in X], "point": list(range(len(X))), "seed_sigma": 0.03}
    lin_t = {**log_t, "kind": "linear", "y": [2.4 + 0.5 * u[1] for u in X]}
    return seal({"schema": SCHEMA, "base": "tiny", "box": RANGES, "targets": {"C_liq_field": log_t, "W_z3.6": lin_t}})


@pytest.mark.parametrize("forge,words", [
    (lambda d: d.update(targets=[1]), "'targets'"),
    (lambda d: d["targets"].update(C_liq_field="x"), "C_liq_field"),
    (lambda d: d["targets"]["C_liq_field"]["X"].__setitem__(0, [0.5]), "'X'"),
    (lambda d: d["targets"]["C_liq_field"].update(X=[], y=[]), "'X'"),
    (lambda d: d["targets"]["C_liq_field"].update(theta=[0.0]), "'theta'"),
    (lambda d: d["targets"]["C_liq_field"]["y"].__setitem__(0, "a"), "'y'"),
    (lambda d: d["targets"]["C_liq_field"].update(kind="cubic"), "kind"),
    (lambda d: d["targets"]["C_liq_field"].update(seed_sigma="x"), "seed_sigma"),
    (lambda d: d.pop("box"), "'box'"),
    (lambda d: d["box"][0].update(lo=2.0, hi=1.0), "lo < hi"),
    (lambda d: d["box"][0].update(lo=0.0), "lo <= 0"),
    (lambda d: d["box"].__setitem__(1, dict(d["box"][0])), "twice"),
    (lambda d: d.pop("base"), "'base'"),
    (lambda d: d.update(base="/etc/passwd"), "not a scene name"),
    (lambda d: d.update(base="nope"), "not a shipped scene"),
    (lambda d: d["box"][0].update(parameter="contact.nope"), "not a scene key"),
    (lambda d: d["box"][0].update(parameter="cell.fill_height_dp"), "not a material key"),
    (lambda d: d["box"][1].update(parameter="friction"), "another spelling"),
])
def test_a_forged_closure_sealed_again_is_one_line(tmp_path, forge, words):
    from workflow.closure.record import read, seal

    doc = closure_doc()
    forge(doc)
    p = tmp_path / "closure.json"
    p.write_text(json.dumps(seal(doc)))
    with pytest.raises(UserError, match="closure.json") as exc:
        read(p)
    assert words in str(exc.value)


def test_a_closure_of_one_seed_a_point_predicts(tmp_path):
    """No point with two seeds: the seed sigma is NaN, written null; sealing, reading and
    predicting it work (it was a ValueError at the seal and a TypeError at the prediction)."""
    from workflow.closure.predict import predict
    from workflow.closure.record import read, seal

    doc = closure_doc()
    for t in doc["targets"].values():
        t["seed_sigma"] = float("nan")
    doc = seal(doc)
    assert doc["targets"]["C_liq_field"]["seed_sigma"] is None
    p = tmp_path / "closure.json"
    p.write_text(json.dumps(doc))
    pr = predict(read(p), np.array([0.5, 0.5]))["C_liq_field"]
    lo, hi = pr["interval_with_seed"]
    assert lo < pr["value"] < hi and pr["seed_sigma"] is None


def test_closure_fit_of_a_one_seed_design(tmp_path, monkeypatch):
    from workflow.closure import gp
    from workflow.closure.fit import fit_closure

    monkeypatch.setattr(gp, "RESTARTS", 0)
    d = design_doc(n=10, seeds=1)
    p = tmp_path / "design" / "sweep.json"
    p.parent.mkdir()
    p.write_text(json.dumps(d))
    doc = fit_closure([p], [])
    c = doc["targets"]["C_liq_field"]
    assert c["seed_sigma"] is None and c["loo"]["fraction_within_2_seed_sigma"] is None
    assert all(r["within_2_seed_sigma"] is None for r in c["loo"]["points"])


@pytest.mark.parametrize("make", [
    lambda p: os.mkfifo(p), lambda p: p.mkdir(), lambda p: p.write_bytes(b"\xff\xfe"), lambda p: p.write_text("[]"),
])
def test_a_closure_that_is_not_a_file_is_one_line(tmp_path, make):
    from workflow.closure.record import read

    p = tmp_path / "closure.json"
    make(p)
    with pytest.raises(UserError, match="closure.json"):
        read(p)


def test_dev_zero_is_not_read_as_a_closure():
    from workflow.closure.record import read

    with pytest.raises(UserError, match="not a regular file"):
        read(Path("/dev/zero"))


# ---------------------------------------------------------------- closure fit: tampered sweep.json, --out

def design_doc(n=12, seeds=2, base="tiny") -> dict:
    from scipy.stats import qmc

    rng = np.random.default_rng(1)
    pts = []
    for i, u in enumerate(qmc.LatinHypercube(d=2, seed=3).random(n)):
        vals = {"C_liq_field": [math.exp(-3 + 1.2 * u[0] + 0.03 * rng.standard_normal()) for _ in range(seeds)],
                "W_z3.6": [2.4 + 0.5 * u[1] ** 2 + 0.03 * rng.standard_normal() for _ in range(seeds)]}
        value = {r["parameter"]: float(math.exp(math.log(r["lo"]) + x * (math.log(r["hi"]) - math.log(r["lo"]))))
                 for r, x in zip(RANGES, u)}
        pts.append({"name": f"design-{i}", "parameter": "design", "value": value, "values": vals})
    return {"schema": "wetshear-sweep/1", "base": base, "seeds": list(range(1, seeds + 1)),
            "design": {"kind": "lhs", "n": n, "seed": 1, "holdout": 0, "ranges": [dict(r) for r in RANGES]}, "points": pts}


@pytest.mark.parametrize("tamper,words", [
    (lambda d: d.update(design="lhs"), "'design'"),
    (lambda d: d["design"].pop("ranges"), "design.ranges"),
    (lambda d: d["design"].update(ranges=[]), "design.ranges"),
    (lambda d: d["design"]["ranges"][0].update(lo="a"), "lo < hi"),
    (lambda d: d["design"]["ranges"][0].update(lo=1.0, hi=1.0), "lo < hi"),
    (lambda d: d["design"]["ranges"][0].update(lo=0.0), "lo <= 0"),
    (lambda d: d["design"]["ranges"][0].pop("parameter"), "names no parameter"),
    (lambda d: d.pop("points"), "'points'"),
    (lambda d: d["points"][0].pop("value"), "'value'"),
    (lambda d: d["points"][0].pop("values"), "'values'"),
    (lambda d: d["points"][0].update(values={"C_liq_field": ["a", "b"]}), "values.C_liq_field"),
    (lambda d: d["points"][0].update(values={"C_liq_field": 5}), "values.C_liq_field"),
    (lambda d: d.update(points=["x"] * 3), "points[0]"),
    (lambda d: d.update(base=5), "'base'"),
    (lambda d: d["design"]["ranges"][1].update(parameter="cell.fill_height_dp"), "not a material key"),
    (lambda d: d["design"]["ranges"][1].update(parameter="friction"), "one scene key"),
])
def test_a_tampered_design_is_one_line_before_the_fit(tmp_path, tamper, words):
    from workflow.closure.data import table

    d = design_doc()
    tamper(d)
    p = tmp_path / "sweep.json"
    p.write_text(json.dumps(d))
    with pytest.raises(UserError, match="sweep.json") as exc:
        table([p], [])
    assert words in str(exc.value)


def test_a_tampered_one_at_a_time_sweep_is_one_line(tmp_path):
    from workflow.closure.data import table

    p = tmp_path / "sweep.json"
    p.write_text(json.dumps(design_doc()))
    q = tmp_path / "oat.json"
    for doc, words in (({"base": "tiny", "base_values": [], "points": []}, "base_values"),
                       ({"base": "tiny", "base_values": {"contact.friction": 0.5}, "points": [{"name": "p", "values": {}}]},
                        "'parameter'")):
        q.write_text(json.dumps(doc))
        with pytest.raises(UserError, match=words):
            table([p], [q])
    os.unlink(q)
    os.mkfifo(q)                                     # a pipe is refused, not waited on
    with pytest.raises(UserError, match="not a regular file"):
        table([p], [q])


def test_closure_out_checked_before_the_fit(tmp_path, monkeypatch):
    from workflow.cli.closure import check_out

    (tmp_path / "file").write_text("x")
    for bad in (tmp_path / "file", tmp_path / "file" / "sub"):
        with pytest.raises(UserError, match="--out"):
            check_out(bad)
    monkeypatch.setattr(os, "access", lambda *a, **k: False)       # what a read-only file system answers
    monkeypatch.setattr(os, "statvfs", lambda p: SimpleNamespace(f_flag=os.ST_RDONLY))
    with pytest.raises(UserError, match="Read-only file system"):
        check_out(tmp_path / "new")
    assert not (tmp_path / "new").exists()


def test_closure_written_whole_or_not_at_all(tmp_path, monkeypatch):
    import workflow.report.closure_figure as cfig
    from workflow.cli.closure import write_closure

    def full(doc, out):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(cfig, "fig_closure", full)
    out = tmp_path / "clo"
    with pytest.raises(UserError, match="No space left"):
        write_closure(out, closure_doc())
    assert not out.exists()                         # neither file, no temporary, not the folder it made


# ---------------------------------------------------------------- laws/grounds leave nothing on a refusal

def test_a_refused_stage_removes_the_folders_its_lock_made(tmp_path, monkeypatch):
    from workflow.cli.laws import stage_folder

    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path))
    run = tmp_path / "paper72"                      # a reference's run folder: made by the lock
    with pytest.raises(UserError):
        with stage_folder(run, "laws"):
            assert (run / "laws").is_dir()
            raise UserError("refused")
    assert not run.exists()
    (run / "laws").mkdir(parents=True)              # folders that were there stay
    with pytest.raises(UserError):
        with stage_folder(run, "laws"):
            raise UserError("refused")
    assert (run / "laws").is_dir() and not any((run / "laws").iterdir())


# ---------------------------------------------------------------- the design's N: ASCII digits only

@pytest.mark.parametrize("text", ["lhs:\u0968", "lhs:\uff18", "sobol:\u0968"])
def test_a_design_size_in_other_digits_is_refused(text):
    from workflow.sweep.design import parse_design

    with pytest.raises(UserError, match="--design"):
        parse_design(text)


# ---------------------------------------------------------------- on the real tiny run

def ws(args, root):
    return subprocess.run(WS + list(map(str, args)), cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "WETSHEAR_RUNS": str(root)})


def one_line(r, *words):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr[-2000:]
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def root(tiny_run, tmp_path_factory):
    root = tmp_path_factory.mktemp("hostile_r3") / "runs"
    shutil.copytree(tiny_run / "dem", root / "tiny" / "dem")
    for st in (["cg", "tiny", "--no-progress"], ["fit", "tiny"]):
        assert ws(st, root).returncode == 0
    return root


@pytest.fixture
def run(root, tmp_path):
    """A private copy of the tiny run (with cg and fit) in a runs root of its own."""
    r = tmp_path / "runs"
    shutil.copytree(root / "tiny", r / "tiny", symlinks=True)
    return r


def _dump(run, kind="atoms", k=3):
    d = run / "tiny" / "dem" / "dumps"
    return sorted(d.glob(f"{kind}.*.txt"), key=lambda p: int(p.name.split(".")[1]))[k]


@pytest.mark.dem
def test_grounds_refuses_a_nan_coordinate_and_leaves_no_folder(run):
    p = _dump(run)
    lines = p.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")) + 1
    parts = lines[i].split()
    parts[2] = "nan"
    lines[i] = " ".join(parts)
    p.write_text("\n".join(lines) + "\n")
    one_line(ws(["grounds", "tiny"], run), p.name, "not a finite number")
    assert not (run / "tiny" / "laws").exists()


@pytest.mark.dem
def test_grounds_quotes_a_damaged_line_on_one_line(run):
    p = _dump(run)
    p.write_bytes(b"ITEM: TIMESTEP\x0bgarbage\x1c\x85more\n" + p.read_bytes())    # line separators of str.splitlines
    one_line(ws(["grounds", "tiny"], run), p.name)
    assert not (run / "tiny" / "laws").exists()


@pytest.mark.dem
def test_grounds_refusals_leave_no_laws_folder(run):
    shutil.rmtree(run / "tiny" / "dem" / "dumps")
    one_line(ws(["grounds", "tiny"], run), "atoms dump")
    assert not (run / "tiny" / "laws").exists()
    one_line(ws(["grounds", ROOT / "validation" / "paper72"], run), "reference directory")


@pytest.mark.dem
def test_laws_refuses_a_run_twice_through_a_link_and_a_T_without_held_out_windows(run):
    (run / "link").symlink_to(run / "tiny")
    tail = ["--laws", "paper", "--bootstrap", "0"]
    one_line(ws(["laws", "tiny", run / "link", "--calibrate-until", "3"] + tail, run), "given twice")
    for T in ("1e300", "100"):
        one_line(ws(["laws", "tiny", "--calibrate-until", T] + tail, run), "--calibrate-until")
    one_line(ws(["laws", "tiny", "--calibrate-until", "6"] + tail, run), "every CG window of tiny")
    one_line(ws(["laws", "tiny", "--calibrate-until", "1e-300"] + tail, run), "--calibrate-until")
    assert not (run / "tiny" / "laws").exists()
    (run / "tiny" / "laws" / "laws.json").mkdir(parents=True)          # refused before the trial's work
    one_line(ws(["laws", "tiny", "--calibrate-until", "3"] + tail, run), "laws.json", "is a directory")


@pytest.mark.dem
def test_laws_of_two_cells_names_the_trial_not_calibrate_on(run):
    line = one_line(ws(["laws", "tiny", ROOT / "validation" / "paper72", "--calibrate-until", "3", "--laws", "paper"], run),
                    "fill height")
    assert "wetshear laws: error: laws: " in line and "--calibrate-on" not in line
    assert not (run / "tiny" / "laws").exists()
