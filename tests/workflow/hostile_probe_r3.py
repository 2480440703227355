# SPDX-License-Identifier: GPL-2.0-or-later
"""The third hostile probe (issue 29's goal, aimed at what the transport laws, the law trial,
the grounds, the closure and the sweep design added): every case ends in one clear line with
exit 2, or in a correct result; nothing outside a run (or the output it names) is read,
written or removed, and nothing half-written is left (docs/workflow.md, "One process per run
folder, bad input, output files").

    .venv/bin/python tests/workflow/hostile_probe_r3.py --runs-root DIR [--only CLASS,...] [--list]

A script run by hand, not collected by pytest (no ``test_`` prefix): it runs a real DEM once.
DIR/stage holds what the cases share, made on the first call and reused after: a real tiny run
(``wetshear dem run tiny --np 1``, then cg, fit, calibrate), a synthetic design sweep.json around
the tiny scene (the format of tests/workflow/test_closure.py design_file()) and the closure
fitted on it (``wetshear closure fit``).  Each case gets a fresh sandbox DIR/cases/cNNN:

- runs/      the runs root (WETSHEAR_RUNS), with a copy of the runs the case needs;
- ref/       a copy of the shipped validation/paper72 when the case needs a paper72 run;
- work/a/b   the working directory;  out/: the outputs a case names;  tmp/: TMPDIR;
- outside/   files that are no run's (a symbolic link pointing there must not be followed).

Each case runs one `wetshear` command in a subprocess (its own session, a time limit, an address
space limit) and is classified:

- OK: exit 0 with a correct result (the case's check), or exit 2 with exactly one stderr line
  ``wetshear CMD: error: ...`` naming the bad option, file or value, no "Traceback";
- FAIL (with its kind): TRACEBACK, HANG (time limit), EXIT0 (bad input accepted), EXIT<n> (no
  clear line), MULTI (several lines), UNNAMED (the line names none of the case's words),
  WROTE (the sandbox or the checkout's shipped folders changed on a refusal, or outside the
  case's outputs on a success), HALF (a temporary or unreadable output left), WRONG (exit 0 but
  the check fails), REFUSED (a valid input refused).

The sandbox is snapshotted (every path under it: kind, size, mtime, inode) before and after
each case; the checkout's validation/, dem_inputs/, docs/ and top level too.  The runs root is
made read-only by a read-only bind mount (``mount --bind`` then ``remount,ro,bind``, root only),
full by a tmpfs filled to its last page.  Prints the count per class and every FAIL with its
command and output; --json FILE writes them.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import shutil
import signal
import stat
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[2]
#: the command, run from this checkout's code (PYTHONPATH=ROOT: a copy of the checkout probes its own code)
WETSHEAR = [sys.executable, "-m", "workflow.cli"]
P72 = ROOT / "validation" / "paper72"
#: checkout folders whose files no command of this probe may change
WATCH_CHECKOUT = ("validation", "dem_inputs", "docs")
#: address-space limit of every case (a hostile value must not take the machine's memory)
AS_LIMIT = 6 << 30


@dataclass
class Case:
    cls: str
    argv: list                      # after `wetshear`; "{SB}" is the sandbox
    expect: str = "refuse"          # refuse | ok | any
    words: tuple = ()               # the refusal names one of these
    needs: tuple = ("tiny",)        # tiny, p72, closure, closure_demo, design, laws_tiny
    setup: Callable | None = None   # setup(sb) after staging
    check: Callable | None = None   # check(sb, proc) -> None or what is wrong (exit 0)
    outputs: tuple = ()             # sandbox-relative prefixes a success may change
    timeout: float = 180
    ro: bool = False                # the runs root read-only
    full: bool = False              # the runs root a full tmpfs
    full_out: bool = False          # out/ a full tmpfs
    as_limit: int = AS_LIMIT
    note: str = ""


# ----------------------------------------------------------------------------- staging

def sh(argv, env_root: Path, timeout=1800, cwd=ROOT):
    r = subprocess.run(WETSHEAR + [str(a) for a in argv], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                       env={**os.environ, "WETSHEAR_RUNS": str(env_root), "PYTHONPATH": str(ROOT)})
    if r.returncode != 0:
        raise SystemExit(f"staging failed: wetshear {' '.join(map(str, argv))}\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}")
    return r


def design_doc(base: str, ranges: list, n: int = 12, holdout: int = 2, seed: int = 3) -> dict:
    """A synthetic design sweep.json (tests/workflow/test_closure.py design_file()): ln C rises
    with the first key, W with the second, two seeds a point."""
    import numpy as np
    from scipy.stats import qmc

    rng = np.random.default_rng(seed)
    pts = []
    for role, u_all in (("design", qmc.LatinHypercube(d=len(ranges), seed=seed).random(n)),
                        ("holdout", qmc.LatinHypercube(d=len(ranges), seed=seed + 1).random(holdout))):
        for i, u in enumerate(u_all):
            t = {"C_liq_field": math.exp(-3.0 + 1.2 * u[0]), "W_z3.6": 2.4 + 0.5 * u[-1] ** 2,
                 "W_z5.4": 2.8 + 0.3 * u[-1], "drain_late": 0.7}
            vals = {k: [v * math.exp(0.03 * rng.standard_normal()) if k == "C_liq_field"
                        else v + 0.03 * rng.standard_normal() for _ in range(2)] for k, v in t.items()}
            value = {r["parameter"]: float(math.exp(math.log(r["lo"]) + x * (math.log(r["hi"]) - math.log(r["lo"]))))
                     for r, x in zip(ranges, u)}
            pts.append({"name": f"{role}-{i}", "parameter": role, "value": value, "values": vals,
                        "scores": {k: float(np.mean(v)) for k, v in vals.items()}, "direction": "outward"})
    return {"schema": "wetshear-sweep/1", "base": base, "shear_s": 6.0, "seeds": [1, 2],
            "design": {"kind": "lhs", "n": n, "seed": 1, "holdout": holdout, "ranges": ranges}, "points": pts}


TINY_RANGES = [{"parameter": "contact.friction", "lo": 0.3, "hi": 1.0, "log": True},
               {"parameter": "liquid.surface_tension_N_m", "lo": 0.01, "hi": 0.04, "log": True}]
DEMO_RANGES = [{"parameter": "contact.friction", "lo": 0.3, "hi": 1.0, "log": True},
               {"parameter": "liquid.surface_tension_N_m", "lo": 0.01, "hi": 0.07, "log": True}]


def oat_doc(base: str) -> dict:
    """A one-at-a-time sweep.json with no point (so that `closure fit --sweep` reads no shipped one)."""
    return {"schema": "wetshear-sweep/1", "base": base, "base_values": {"contact.friction": 0.5}, "points": []}


def build_stage(stage: Path) -> None:
    runs = stage / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    tiny = runs / "tiny"
    if not (tiny / "calibrate" / "calibration.json").exists():
        print("stage: tiny DEM run, cg, fit, calibrate", flush=True)
        if not (tiny / "dem" / "complete.json").exists():
            sh(["dem", "run", "tiny", "--np", "1"], runs)
        for s in (["cg", "tiny", "--no-progress"], ["fit", "tiny"], ["calibrate", "tiny"]):
            sh(s, runs)
    for name, base, ranges in (("design", "tiny", TINY_RANGES), ("design_demo", "demo", DEMO_RANGES)):
        d = stage / name
        if not (d / "sweep.json").exists():
            d.mkdir(exist_ok=True)
            (d / "sweep.json").write_text(json.dumps(design_doc(base, ranges)))
            (d / "oat.json").write_text(json.dumps(oat_doc(base)))
        c = stage / f"closure_{name}"
        if not (c / "closure.json").exists():
            print(f"stage: closure fit of {d / 'sweep.json'}", flush=True)
            sh(["closure", "fit", "--design", d / "sweep.json", "--sweep", d / "oat.json", "--out", c], runs)
    lt = stage / "laws_tiny" / "laws.json"
    if not lt.exists():
        print("stage: a law trial of tiny (laws.json for --law auto)", flush=True)
        scratch = stage / "scratch"
        shutil.rmtree(scratch, ignore_errors=True)
        shutil.copytree(tiny, scratch / "tiny", symlinks=True)
        sh(["laws", "tiny", "--calibrate-until", "3", "--laws", "paper,immobile", "--bootstrap", "0"], scratch)
        lt.parent.mkdir(exist_ok=True)
        shutil.copy(scratch / "tiny" / "laws" / "laws.json", lt)
        shutil.rmtree(scratch)


def stage_case(stage: Path, sb: Path, case: Case) -> None:
    for d in ("runs", "work/a/b", "out", "tmp", "outside", "ref"):
        (sb / d).mkdir(parents=True, exist_ok=True)
    (sb / "outside" / "secret.txt").write_text("OUTSIDE-SECRET-LINE\n")
    if "tiny" in case.needs:
        shutil.copytree(stage / "runs" / "tiny", sb / "runs" / "tiny", symlinks=True)
    if "p72" in case.needs:
        shutil.copytree(P72, sb / "ref" / "paper72", symlinks=True)
    if "closure" in case.needs:
        (sb / "closure").mkdir(exist_ok=True)
        shutil.copy(stage / "closure_design" / "closure.json", sb / "closure" / "closure.json")
    if "closure_demo" in case.needs:
        (sb / "closure_demo").mkdir(exist_ok=True)
        shutil.copy(stage / "closure_design_demo" / "closure.json", sb / "closure_demo" / "closure.json")
    if "design" in case.needs:
        shutil.copytree(stage / "design", sb / "design")
    if "laws_tiny" in case.needs:
        (sb / "runs" / "tiny" / "laws").mkdir(parents=True, exist_ok=True)
        shutil.copy(stage / "laws_tiny" / "laws.json", sb / "runs" / "tiny" / "laws" / "laws.json")


# ----------------------------------------------------------------------------- snapshots

def snap(root: Path, skip=()) -> dict:
    out = {}
    root = Path(root)
    if not root.exists():
        return out
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        rel_dir = os.path.relpath(dirpath, root)
        dirnames[:] = [d for d in dirnames if d not in skip and d != "__pycache__"]
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            rel = os.path.normpath(os.path.join(rel_dir, n))
            try:
                st = os.lstat(p)
            except OSError:
                continue
            if stat.S_ISLNK(st.st_mode):
                out[rel] = ("l", os.readlink(p))
            elif stat.S_ISDIR(st.st_mode):
                out[rel] = ("d",)
            else:
                out[rel] = ("f", st.st_size, st.st_mtime_ns, st.st_ino, stat.S_IFMT(st.st_mode))
    return out


def checkout_snap() -> dict:
    out = {}
    for d in WATCH_CHECKOUT:
        out.update({f"{d}/{k}": v for k, v in snap(ROOT / d).items()})
    for p in ROOT.iterdir():
        if p.is_file():
            st = p.lstat()
            out[p.name] = ("f", st.st_size, st.st_mtime_ns, st.st_ino)
        elif p.name not in (".git", ".venv", "runs") and not p.name.startswith("."):
            out[p.name] = ("d",)
    return out


def diff(a: dict, b: dict) -> list[str]:
    out = []
    for k in sorted(set(a) | set(b)):
        if k not in a:
            out.append(f"+{k}")
        elif k not in b:
            out.append(f"-{k}")
        elif a[k] != b[k]:
            out.append(f"~{k}")
    return out


# ----------------------------------------------------------------------------- mounts

def _mount(*args) -> bool:
    return subprocess.run(["mount", *args], capture_output=True).returncode == 0


def make_ro(path: Path) -> bool:
    if not _mount("--bind", str(path), str(path)):
        return False
    if not _mount("-o", "remount,ro,bind", str(path)):
        subprocess.run(["umount", str(path)], capture_output=True)
        return False
    return True


def make_full_tmpfs(path: Path, content_from: Path | None = None, mounts: list | None = None) -> bool:
    """A tmpfs at ``path`` holding a copy of ``content_from``'s children, filled to its last page
    (the mount is appended to ``mounts`` as soon as it exists, so that the caller unmounts it)."""
    size = 4 << 20
    if content_from is not None:
        size += sum(f.stat().st_size for f in content_from.rglob("*") if f.is_file() and not f.is_symlink())
        size += 8 << 20
    path.mkdir(parents=True, exist_ok=True)
    if not _mount("-t", "tmpfs", "-o", f"size={size // 1024}k", "tmpfs", str(path)):
        return False
    if mounts is not None:
        mounts.append(path)
    if content_from is not None:
        for c in content_from.iterdir():
            (shutil.copytree if c.is_dir() else shutil.copy)(c, path / c.name, **({"symlinks": True} if c.is_dir() else {}))
    try:
        fd = os.open(path / ".filler", os.O_WRONLY | os.O_CREAT, 0o644)
    except OSError:
        return True
    try:
        for n in (1 << 20, 65536, 4096, 512, 1):
            try:
                while os.write(fd, b"\0" * n) > 0:
                    pass
            except OSError:
                pass
    finally:
        os.close(fd)
    return True


def umount(path: Path) -> None:
    for _ in range(3):
        if subprocess.run(["umount", str(path)], capture_output=True).returncode != 0:
            break


# ----------------------------------------------------------------------------- running a case

def _limits(as_limit):
    def pre():
        resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
    return pre


def fmt(argv) -> str:
    import shlex

    return "wetshear " + " ".join(shlex.quote(a) for a in argv)


def run_case(stage: Path, cases_dir: Path, i: int, case: Case, before_checkout: dict) -> dict:
    sb = cases_dir / f"c{i:03d}"
    if sb.exists():
        for m in (sb / "runs", sb / "out"):
            umount(m)
        shutil.rmtree(sb)
    mounts = []
    res = {"i": i, "cls": case.cls, "expect": case.expect, "note": case.note}
    try:
        if case.full:
            (sb / "runs").mkdir(parents=True)
            if not make_full_tmpfs(sb / "runs", stage / "runs" if "tiny" in case.needs else None, mounts):
                res.update(kind="SKIP", detail="tmpfs not mountable")
                return res
            case = Case(**{**case.__dict__, "needs": tuple(n for n in case.needs if n != "tiny")})
        stage_case(stage, sb, case)
        if case.full_out:
            shutil.rmtree(sb / "out")
            if not make_full_tmpfs(sb / "out", None, mounts):
                res.update(kind="SKIP", detail="tmpfs not mountable")
                return res
        if case.setup is not None:
            case.setup(sb)
        argv = [a.replace("{SB}", str(sb)) for a in case.argv]
        res["argv"] = argv
        if case.ro:
            if not make_ro(sb / "runs"):
                res.update(kind="SKIP", detail="read-only bind mount not permitted")
                return res
            mounts.append(sb / "runs")
        before = snap(sb)
        env = {k: v for k, v in os.environ.items() if k not in ("WETSHEAR_RUNS",)}
        env.update(WETSHEAR_RUNS=str(sb / "runs"), TMPDIR=str(sb / "tmp"), PYTHONDONTWRITEBYTECODE="1", PYTHONPATH=str(ROOT),
                   OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
        t0 = time.perf_counter()
        proc = subprocess.Popen(WETSHEAR + argv, cwd=sb / "work" / "a" / "b", stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, env=env, text=True,
                                errors="replace", start_new_session=True, preexec_fn=_limits(case.as_limit))
        try:
            out, err = proc.communicate(timeout=case.timeout)
            hung = False
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)      # the case's own session (start_new_session)
            out, err = proc.communicate()
            hung = True
        res["wall_s"] = round(time.perf_counter() - t0, 2)
        res.update(rc=proc.returncode, stdout=out[-1500:], stderr=err[-3000:])
        after = snap(sb)
        changed = diff(before, after)
        co = diff(before_checkout, checkout_snap())
        res["changed"] = changed[:40]
        res["checkout_changed"] = co[:20]
        res["kind"], res["detail"] = classify(case, sb, proc.returncode, out, err, hung, changed, co,
                                              SimpleProc(proc.returncode, out, err))
    finally:
        for m in reversed(mounts):
            umount(m)
    return res


@dataclass
class SimpleProc:
    returncode: int
    stdout: str
    stderr: str


def _temporaries(changed: list[str]) -> list[str]:
    return [c for c in changed if c.startswith("+") and (c.endswith(".tmp") or "/.tmp" in c or c.startswith("+tmp/"))]


def classify(case: Case, sb: Path, rc, out, err, hung, changed, co, proc):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if hung:
        return "HANG", f"still running after {case.timeout:g} s"
    if "Traceback" in err:
        return "TRACEBACK", " | ".join(lines[-3:])[:600]
    if co:
        return "WROTE", f"the checkout changed: {co[:5]}"
    if _temporaries(changed):
        return "HALF", f"temporaries left: {_temporaries(changed)[:5]}"
    if rc == 2:
        if len(lines) != 1:
            return "MULTI", " | ".join(lines)[:600]
        line = lines[0]
        if not (line.startswith("wetshear") and ": error: " in line):
            return "EXIT2", line[:400]
        if changed:
            return "WROTE", f"refused but changed: {changed[:6]}"
        if "OUTSIDE-SECRET" in err:
            return "WROTE", "the refusal quotes a file outside the run"
        if case.words and not any(w.lower() in line.lower() for w in case.words):
            return "UNNAMED", line[:400]
        if case.expect == "ok":
            return "REFUSED", line[:400]
        return "OK", line[:300]
    if rc == 0:
        if case.expect == "refuse":
            return "EXIT0", (out.strip().splitlines() or [""])[-1][:300]
        allowed = [p.rstrip("/") for p in case.outputs]
        bad = [c for c in changed if not any(c[1:] == p or c[1:].startswith(p + "/") for p in allowed)]
        if bad:
            return "WROTE", f"changed outside its outputs {case.outputs}: {bad[:6]}"
        if "OUTSIDE-SECRET" in out or "OUTSIDE-SECRET" in err:
            return "WROTE", "a file outside the run was read into the output"
        if case.check is not None:
            try:
                why = case.check(sb, proc)
            except Exception as exc:     # noqa: BLE001  (the check's own failure is the finding)
                why = f"check raised {type(exc).__name__}: {exc}"
            if why:
                return "WRONG", why[:400]
        return "OK", (out.strip().splitlines() or [""])[-1][:300]
    return f"EXIT{rc}", " | ".join(lines[-3:])[:600]


# ----------------------------------------------------------------------------- checks

def json_at(rel: str, test: Callable | None = None):
    """A check: sandbox-relative JSON file exists, parses (no NaN tokens) and ``test(doc)`` holds."""
    def check(sb, proc):
        p = sb / rel
        if not p.is_file():
            return f"{rel} not written"
        text = p.read_text()
        if "NaN" in text or "Infinity" in text:
            return f"{rel} holds NaN/Infinity tokens"
        doc = json.loads(text)
        if test is not None and not test(doc):
            return f"{rel}: its content fails the check"
        return None
    return check


def stdout_json(test: Callable | None = None):
    def check(sb, proc):
        doc = json.loads(proc.stdout)
        if test is not None and not test(doc):
            return "stdout JSON fails the check"
        return None
    return check


def all_of(*checks):
    def check(sb, proc):
        for c in checks:
            why = c(sb, proc)
            if why:
                return why
        return None
    return check


def finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def stdout_has(word: str):
    def check(sb, proc):
        return None if word in proc.stdout else f"stdout lacks {word!r}"
    return check


# ----------------------------------------------------------------------------- setup helpers

def write(rel: str, text: str | bytes):
    def setup(sb):
        p = sb / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text.replace("{SB}", str(sb)))
    return setup


def symlink(rel: str, target: str):
    def setup(sb):
        p = sb / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if p.exists() or p.is_symlink():
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
        os.symlink(target.replace("{SB}", str(sb)), p)
    return setup


def remove(rel: str):
    def setup(sb):
        p = sb / rel
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()
    return setup


def mkdir(rel: str):
    def setup(sb):
        p = sb / rel
        if p.is_file() or p.is_symlink():
            p.unlink()
        p.mkdir(parents=True, exist_ok=True)
    return setup


def fifo(rel: str):
    def setup(sb):
        p = sb / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if p.exists() or p.is_symlink():
            p.unlink()
        os.mkfifo(p)
    return setup


def chain(*fs):
    def setup(sb):
        for f in fs:
            f(sb)
    return setup


def edit_json(rel: str, fn: Callable, reseal: bool = False):
    """fn(doc) edits the JSON in place (its return value is ignored); ``reseal``: the closure's
    sha256 recomputed (a forgery)."""
    def setup(sb):
        p = sb / rel
        doc = json.loads(p.read_text())
        fn(doc)
        if reseal:
            import hashlib

            body = {k: v for k, v in doc.items() if k != "sha256"}
            doc["sha256"] = hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":"),
                                                      allow_nan=False).encode()).hexdigest()
        p.write_text(json.dumps(doc))
    return setup


def truncate(rel: str, fraction: float = 0.5):
    def setup(sb):
        p = sb / rel
        data = p.read_bytes()
        p.write_bytes(data[: int(len(data) * fraction)])
    return setup


def scene_toml(rel: str, replace: dict):
    def setup(sb):
        text = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
        for a, b in replace.items():
            assert a in text, a
            text = text.replace(a, b)
        p = sb / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return setup


def copy_run(src: str, dst: str, seed: int | None = None):
    def setup(sb):
        shutil.copytree(sb / src, sb / dst, symlinks=True)
        if seed is not None:
            p = sb / dst / "dem" / "run.json"
            doc = json.loads(p.read_text())
            doc["seed"] = seed
            p.write_text(json.dumps(doc))
    return setup


def sed(rel: str, a: str, b: str):
    def setup(sb):
        p = sb / rel
        p.write_text(p.read_text().replace(a, b))
    return setup


# ----------------------------------------------------------------------------- the cases

CAL = ["calibrate", "tiny", "--estimators", "field", "--bootstrap", "0"]
FC = ["forecast", "tiny", "--calibrate-until", "3", "--bootstrap", "0"]
CONT = ["continuum", "--model", "simplified", "--W", "3", "--times", "1,2", "--json"]
LAWS = ["laws", "tiny", "--calibrate-until", "3", "--bootstrap", "0"]
TRADE = ["forecast-trade", "tiny", "--T", "3", "--bootstrap", "0", "--no-band-check"]
SWEEP = ["sweep", "tiny", "--emit-slurm", "{SB}/out/slurm"]
CLOSURE = "{SB}/closure/closure.json"
LAWS_OK = ("runs/tiny/laws/",)
FC_OUT = ("runs/tiny/forecast",)
CAL_OUT = ("runs/tiny/calibrate/",)

CAL_OK = json_at("runs/tiny/calibrate/calibration.json", lambda d: finite(d["C_liq"]))
LAWS_CHECK = json_at("runs/tiny/laws/laws.json",
                     lambda d: d["schema"] == "wetshear-laws/1" and "reason" in d["selection"])


def fc_ok(name):
    return json_at(f"runs/tiny/forecast/{name}", lambda d: finite(d["C_liq"]) and isinstance(d["x_c_error"], dict))


BAD_LAW_NAMES = ["", " ", "nope", "Paper", "PAPER", "pap", "p\u00e4per", "paper\u200b", "\u6cd5", "paper ",
                 "paper,immobile", "../paper", "a" * 300, "__init__", "LAWS", "-1", "paper\t"]


def law_name_cases() -> list[Case]:
    out = []
    for n in BAD_LAW_NAMES:
        w = ("law", "--law", "laws")
        out.append(Case("law-name", CAL + ["--law", n], words=w))
        out.append(Case("law-name", FC + ["--law", n], words=w))
        out.append(Case("law-name", CONT + ["--law", n], words=w, needs=()))
    for lst in ["", ",", " , ", "nope", "paper,paper", "paper,Paper", "p\u00e4per", "paper,nope", "auto",
                "paper,,paper", "a" * 300]:
        out.append(Case("law-name", LAWS + ["--laws", lst], words=("--laws", "law")))
    for lst in ["", "immobile", "paper,paper", "paper,rupture", "paper,nope", "paper,auto", "p\u00e4per", ",", "immobile,paper"]:
        out.append(Case("law-name", TRADE + ["--laws", lst], words=("--laws", "law")))
    # the diagnostic law (data over the whole run): the trial explains with it, forecasts none
    out.append(Case("law-name", LAWS + ["--laws", "rupture"], expect="any", outputs=LAWS_OK, timeout=300,
                    check=json_at("runs/tiny/laws/laws.json", lambda d: d["selection"]["law"] is None
                                  and "error" in d["entries"]["rupture"]["own_seed"]["tiny"])))
    out.append(Case("law-name", FC + ["--law", "rupture"], words=("rupture", "whole run")))
    out.append(Case("law-name", CONT + ["--law", "rupture"], words=("rupture",), needs=()))
    out.append(Case("law-name", CONT + ["--law", "depth"], words=("depth",), needs=()))
    out.append(Case("law-name", CONT + ["--law", "auto"], words=("auto",), needs=()))
    # valid names
    out.append(Case("law-name", CAL + ["--law", "immobile", "--param", "f_immobile=0.2"], expect="ok",
                    outputs=CAL_OUT, check=all_of(CAL_OK, json_at("runs/tiny/calibrate/calibration.json",
                                                                 lambda d: d["setup"]["law"] == "immobile"))))
    out.append(Case("law-name", FC + ["--law", "grain", "--param", "r_grain=0.5"], expect="ok", outputs=FC_OUT,
                    check=fc_ok("forecast_T3_law-grain.json")))
    out.append(Case("law-name", CONT + ["--law", "gravity", "--param", "kappa=0.1"], expect="ok", needs=(),
                    check=stdout_json(lambda d: all(finite(f["x_c"]) for f in d["features"]))))
    out.append(Case("law-name", CONT + ["--law", "paper"], expect="ok", needs=(), check=stdout_json()))
    out.append(Case("law-name", LAWS + ["--laws", "paper"], expect="ok", outputs=LAWS_OK, check=LAWS_CHECK))
    out.append(Case("law-name", TRADE + ["--laws", "paper,immobile"], expect="ok", outputs=FC_OUT, timeout=400,
                    check=json_at("runs/tiny/forecast/forecast.json")))
    out.append(Case("law-name", CAL + ["--law", "depth"], expect="any", outputs=CAL_OUT, check=CAL_OK, timeout=400))
    out.append(Case("law-name", CAL + ["--law", "aging"], words=("t_age",)))
    return out


PARAM_VALUES = {
    "immobile": ["f_immobile=nan", "f_immobile=inf", "f_immobile=-inf", "f_immobile=1e400", "f_immobile=-0.01",
                 "f_immobile=0.96", "f_immobile=0.5m", "f_immobile=0.5 0.1", "f_immobile=0x1", "f_immobile=",
                 "f_immobile", "=0.1", "", "=", "f_immobile==0.1", "F_IMMOBILE=0.1", "f_immobile=0.1=2",
                 "kappa=1", "C_liq=1", "C_liq=nan", "f_immobile=NaN", "f_immobile=1e-400x", "f_immobile=\u2212" "0.1"],
    "grain": ["r_grain=101", "r_grain=-1", "r_grain=1e308", "r_grain=nan", "r_grain=5 %", "t_age=5"],
    "aging": ["t_age=0", "t_age=1e7", "t_age=-5", "t_age=inf", "t_age=1e-4"],
    "gravity": ["kappa=-1", "kappa=11", "kappa=nan", "kappa=1/d_p"],
    "paper": ["f_immobile=0.1", "C_liq=3", "x=1"],
}


def param_cases() -> list[Case]:
    out = []
    for law, values in PARAM_VALUES.items():
        for v in values:
            key = v.partition("=")[0].strip() or "--param"
            w = ("--param", "param", key, law)
            out.append(Case("law-param", CAL + ["--law", law, "--param", v], words=w))
            out.append(Case("law-param", FC + ["--law", law, "--param", v], words=w))
            out.append(Case("law-param", CONT + ["--law", law, "--param", v], words=w, needs=()))
    twice = ["--law", "immobile", "--param", "f_immobile=0.1", "--param", "f_immobile=0.2"]
    out.append(Case("law-param", CAL + twice, words=("twice",)))
    out.append(Case("law-param", FC + twice, words=("twice",)))
    out.append(Case("law-param", CONT + twice, words=("twice",), needs=()))
    same = ["--law", "immobile", "--param", "f_immobile=0.1", "--param", "f_immobile=0.1"]
    out.append(Case("law-param", CAL + same, words=("twice",)))
    # --param without --law: the paper's law has no parameter
    out.append(Case("law-param", CAL + ["--param", "f_immobile=0.1"], words=("f_immobile", "paper")))
    # the edges of a range are valid
    out.append(Case("law-param", CONT + ["--law", "immobile", "--param", "f_immobile=0.95"], expect="ok", needs=(),
                    check=stdout_json()))
    out.append(Case("law-param", CONT + ["--law", "immobile", "--param", "f_immobile=0"], expect="ok", needs=(),
                    check=stdout_json()))
    out.append(Case("law-param", CONT + ["--law", "aging", "--param", "t_age=1e6"], expect="ok", needs=(),
                    check=stdout_json()))
    out.append(Case("law-param", CONT + ["--law", "immobile", "--param", " f_immobile = 0.3 "], expect="any", needs=(),
                    check=stdout_json()))
    return out


def auto_cases() -> list[Case]:
    out = []
    LJ = "runs/tiny/laws/laws.json"
    docs = {
        "not JSON": "{not json",
        "empty": "",
        "a list": "[]",
        "an empty object": "{}",
        "selection null": json.dumps({"selection": None}),
        "no law selected": json.dumps({"selection": {"law": None, "reason": "none passes"}}),
        "no law, reason a number": json.dumps({"selection": {"law": None, "reason": 5}}),
        "unknown law": json.dumps({"selection": {"law": "nope"}}),
        "law a number": json.dumps({"selection": {"law": 5}}),
        "law a list": json.dumps({"selection": {"law": ["paper"]}}),
        "selection a string": json.dumps({"selection": "paper"}),
        "selection a list": json.dumps({"selection": ["paper"]}),
        "law with a path": json.dumps({"selection": {"law": "../paper"}}),
        "NaN token": '{"selection": {"law": NaN}}',
        "not UTF-8": b"\xff\xfe{\x00",
        "law empty": json.dumps({"selection": {"law": ""}}),
    }
    for what, text in docs.items():
        for base in (CAL, FC):
            out.append(Case("law-auto", base + ["--law", "auto"], setup=write(LJ, text),
                            words=("laws.json", "--law auto", "law"), note=what))
    for base in (CAL, FC):
        out.append(Case("law-auto", base + ["--law", "auto"], words=("laws.json",), note="no law trial"))
        out.append(Case("law-auto", base + ["--law", "auto"], setup=mkdir(LJ), words=("laws.json",), note="a directory"))
        out.append(Case("law-auto", base + ["--law", "auto"], setup=fifo(LJ), words=("laws.json",), timeout=60,
                        note="a FIFO"))
        out.append(Case("law-auto", base + ["--law", "auto"], setup=symlink(LJ, "{SB}/outside/secret.txt"),
                        words=("laws.json", "link", "outside"), note="a link to a file outside the run"))
    # the diagnostic law selected: calibrate may use it, a forecast may not
    out.append(Case("law-auto", FC + ["--law", "auto"], setup=write(LJ, json.dumps({"selection": {"law": "rupture"}})),
                    words=("rupture",)))
    # a real selection (the staged trial of tiny) is taken
    out.append(Case("law-auto", CAL + ["--law", "auto"], expect="any", needs=("tiny", "laws_tiny"), outputs=CAL_OUT,
                    check=json_at("runs/tiny/calibrate/calibration.json", lambda d: "law_selection" in d),
                    words=("selects no law",)))
    out.append(Case("law-auto", CAL + ["--law", "auto"], expect="ok", outputs=CAL_OUT,
                    setup=write(LJ, json.dumps({"selection": {"law": "immobile", "reason": "probe"}})),
                    check=json_at("runs/tiny/calibrate/calibration.json",
                                  lambda d: d["setup"]["law"] == "immobile" and d["law_selection"]["law"] == "immobile"),
                    timeout=400))
    out.append(Case("law-auto", FC + ["--law", "auto", "--param", "f_immobile=0.2"], expect="ok", outputs=FC_OUT,
                    setup=write(LJ, json.dumps({"selection": {"law": "immobile", "reason": "probe"}})),
                    check=fc_ok("forecast_T3_law-immobile.json")))
    # --law auto of another run: --calibrate-on names the run whose trial counts
    out.append(Case("law-auto", FC + ["--law", "auto", "--calibrate-on", "tiny2"], setup=copy_run("runs/tiny", "runs/tiny2"),
                    words=("laws.json",)))
    return out


def prior_cases() -> list[Case]:
    out = []
    base = FC + ["--law", "aging", "--prior"]
    P = "{SB}/out/prior.json"

    def entries(d):
        return json.dumps({"entries": d})

    docs = {
        "empty": "",
        "not JSON": "{",
        "a list": "[1]",
        "no entries": "{}",
        "entries a list": json.dumps({"entries": [1]}),
        "wrong law": entries({"immobile": {"whole_run": {"tiny-s2": {"params": {"f_immobile": 0.2}}}}}),
        "only the own run": entries({"aging": {"whole_run": {"tiny": {"params": {"t_age": 5.0}}}}}),
        "entry a string": entries({"aging": "x"}),
        "whole_run a list": entries({"aging": {"whole_run": [1]}}),
        "a run a number": entries({"aging": {"whole_run": {"tiny-s2": 5}}}),
        "params a string": entries({"aging": {"whole_run": {"tiny-s2": {"params": "t_age=5"}}}}),
        "value a string": entries({"aging": {"whole_run": {"tiny-s2": {"params": {"t_age": "5"}}}}}),
        "value a bool": entries({"aging": {"whole_run": {"tiny-s2": {"params": {"t_age": True}}}}}),
        "value NaN": '{"entries": {"aging": {"whole_run": {"tiny-s2": {"params": {"t_age": NaN}}}}}}',
        "value negative": entries({"aging": {"whole_run": {"tiny-s2": {"params": {"t_age": -5.0}}}}}),
        "value out of range": entries({"aging": {"whole_run": {"tiny-s2": {"params": {"t_age": 1e12}}}}}),
        "value infinite": '{"entries": {"aging": {"whole_run": {"tiny-s2": {"params": {"t_age": Infinity}}}}}}',
        "not UTF-8": b"\xff\xfe",
    }
    for what, text in docs.items():
        out.append(Case("prior", base + [P], setup=write("out/prior.json", text),
                        words=("--prior", "prior.json", "t_age"), note=what))
    out.append(Case("prior", base + ["{SB}/out/none.json"], words=("--prior", "none.json")))
    out.append(Case("prior", base + ["{SB}/out"], words=("--prior", "out")))
    out.append(Case("prior", base + ["{SB}/out/fifo.json"], setup=fifo("out/fifo.json"), words=("fifo.json",),
                    timeout=60))
    out.append(Case("prior", base + ["{SB}/out/loop.json"], setup=symlink("out/loop.json", "{SB}/out/loop.json"),
                    words=("loop.json",)))
    out.append(Case("prior", base + ["/dev/zero"], words=("/dev/zero",), timeout=60, as_limit=3 << 30))
    out.append(Case("prior", base + ["x" * 300], words=("--prior", "x" * 40)))
    good = entries({"aging": {"whole_run": {"tiny": {"params": {"t_age": 999.0}}, "tiny-s2": {"params": {"t_age": 4.0}},
                                            "tiny-s3": {"params": {"t_age": 8.0}}}}})
    out.append(Case("prior", base + [P], expect="ok", setup=write("out/prior.json", good), outputs=FC_OUT,
                    check=json_at("runs/tiny/forecast/forecast_T3_law-aging.json",
                                  lambda d: d["law_prior"]["params"] == {"t_age": 6.0})))
    # a prior that is not needed (the law determined, or no parameter) is not used
    out.append(Case("prior", FC + ["--law", "paper", "--prior", "{SB}/out/none.json"], expect="any", outputs=FC_OUT,
                    check=fc_ok("forecast_T3.json"), words=("none.json",)))
    # --prior with --closure: the closure forecast calibrates nothing
    out.append(Case("prior", ["forecast", "tiny", "--closure", CLOSURE, "--prior", P], needs=("tiny", "closure"),
                    setup=write("out/prior.json", good), words=("--prior", "--closure")))
    return out


def laws_cases() -> list[Case]:
    out = []
    L = ["laws"]
    out.append(Case("laws-cmd", L + ["--calibrate-until", "3"], words=("RUN", "required")))
    out.append(Case("laws-cmd", L + ["tiny"], words=("--calibrate-until",)))
    tail = ["--calibrate-until", "3", "--laws", "paper", "--bootstrap", "0"]
    out.append(Case("laws-cmd", L + ["tiny", "tiny"] + tail, words=("twice",)))
    out.append(Case("laws-cmd", L + ["tiny", "{SB}/runs/tiny"] + tail, words=("twice",)))
    out.append(Case("laws-cmd", L + ["tiny", "{SB}/runs/tiny/"] + tail, words=("twice",)))
    out.append(Case("laws-cmd", L + ["tiny", "{SB}/runs/link"] + tail, setup=symlink("runs/link", "{SB}/runs/tiny"),
                    words=("twice", "link")))
    out.append(Case("laws-cmd", L + ["tiny", "../../../runs/tiny"] + tail, words=("twice",)))
    out.append(Case("laws-cmd", L + ["tiny", "{SB}/ref/paper72"] + tail, needs=("tiny", "p72"),
                    words=("paper72", "particle diameter", "d_p", "cell")))
    out.append(Case("laws-cmd", L + ["{SB}/ref/paper72", "tiny"] + tail, needs=("tiny", "p72"),
                    words=("tiny", "particle diameter", "d_p", "cell")))
    for T in ["0", "-1", "nan", "inf", "-inf", "1e300", "1e-300", "100", "3s", "", "0x3", "1e309", "-0"]:
        out.append(Case("laws-cmd", L + ["tiny", "--calibrate-until", T, "--laws", "paper", "--bootstrap", "0"],
                        words=("--calibrate-until", "calibrate_until", "T "), note=f"T={T}"))
    for B in ["-1", "10001", "1000000000", "1e9", "", "nan", "99999999999999999999999"]:
        out.append(Case("laws-cmd", L + ["tiny", "--calibrate-until", "3", "--laws", "paper", "--bootstrap", B],
                        words=("--bootstrap", "bootstrap")))
    out.append(Case("laws-cmd", L + ["tiny"] + tail, setup=remove("runs/tiny/cg"), words=("fields.h5", "cg")))
    out.append(Case("laws-cmd", L + ["tiny"] + tail, setup=chain(remove("runs/tiny/laws"), write("runs/tiny/laws", "x")),
                    words=("laws",)))
    out.append(Case("laws-cmd", L + ["tiny"] + tail, setup=mkdir("runs/tiny/laws/laws.json"), words=("laws.json",)))
    out.append(Case("laws-cmd", L + ["tiny"] + tail, setup=symlink("runs/tiny/laws", "{SB}/outside"),
                    words=("laws", "link")))
    out.append(Case("laws-cmd", L + ["tiny"] + tail, expect="any", outputs=LAWS_OK, check=LAWS_CHECK,
                    setup=chain(mkdir("runs/tiny/laws"), symlink("runs/tiny/laws/laws.json", "{SB}/outside/secret.txt")),
                    words=("laws.json", "link")))
    out.append(Case("laws-cmd", L + ["{SB}/elsewhere/tiny"] + tail, setup=copy_run("runs/tiny", "elsewhere/tiny"),
                    words=("outside the runs root", "elsewhere")))
    out.append(Case("laws-cmd", L + ["tiny", "tiny2"] + tail, expect="ok", outputs=LAWS_OK, timeout=400,
                    setup=copy_run("runs/tiny", "runs/tiny2", seed=2),
                    check=json_at("runs/tiny/laws/laws.json", lambda d: d["runs"] == ["tiny", "tiny2"]
                                  and d["seed_spread"]["pairs"] == 1)))
    out.append(Case("laws-cmd", L + ["{SB}/ref/paper72", "--calibrate-until", "20", "--laws", "paper", "--bootstrap", "0"],
                    needs=("p72",), expect="ok", outputs=("runs/paper72/",), timeout=400,
                    check=json_at("runs/paper72/laws/laws.json", lambda d: d["runs"] == ["paper72"])))
    out.append(Case("laws-cmd", L + ["{SB}/runs/tiny"] + tail, expect="ok", outputs=LAWS_OK, check=LAWS_CHECK))
    out.append(Case("laws-cmd", L + ["tiny", "--calibrate-until", "6", "--laws", "paper", "--bootstrap", "0"],
                    expect="any", outputs=LAWS_OK, check=LAWS_CHECK, words=("--calibrate-until", "held-out", "window")))
    out.append(Case("laws-cmd", L + ["tiny", "--calibrate-until", "0.5", "--laws", "paper", "--bootstrap", "0"],
                    expect="any", outputs=LAWS_OK, check=LAWS_CHECK, words=("--calibrate-until", "window")))
    return out


def grounds_cases() -> list[Case]:
    out = []
    G = ["grounds", "tiny"]
    GO = ("runs/tiny/laws/",)
    ok = json_at("runs/tiny/laws/grounds.json", lambda d: d["schema"] == "wetshear-grounds/1" and len(d["quarters"]) == 4)
    D = "runs/tiny/dem/dumps"

    def first(kind):
        def f(sb):
            return sorted((sb / D).glob(f"{kind}.*.txt"), key=lambda p: int(p.name.split(".")[1]))[3]
        return f

    def on_first(kind, action):
        def setup(sb):
            p = first(kind)(sb)
            action(sb, p)
        return setup

    def link_inside(sb, p):
        q = sb / "runs" / "tiny" / "dem" / f"copy.{p.name}"
        shutil.copy(p, q)
        p.unlink()
        os.symlink(q, p)

    def link_outside(sb, p):
        q = sb / "outside" / p.name
        shutil.copy(p, q)
        with open(q, "a") as f:
            f.write("OUTSIDE-SECRET-LINE\n")
        p.unlink()
        os.symlink(q, p)

    def half(sb, p):
        data = p.read_bytes()
        p.write_bytes(data[: len(data) // 2])

    def empty(sb, p):
        p.write_bytes(b"")

    def garbage(sb, p):
        p.write_bytes(os.urandom(4096))

    def as_dir(sb, p):
        p.unlink()
        p.mkdir()

    def as_fifo(sb, p):
        p.unlink()
        os.mkfifo(p)

    def nan_coords(sb, p):
        lines = p.read_text().splitlines()
        i = next(k for k, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")) + 1
        parts = lines[i].split()
        parts[2] = "nan"
        lines[i] = " ".join(parts)
        p.write_text("\n".join(lines) + "\n")

    def keep_three(sb):
        for kind in ("atoms", "bridges"):
            files = sorted((sb / D).glob(f"{kind}.*.txt"), key=lambda p: int(p.name.split(".")[1]))
            for p in files[3:]:
                p.unlink()

    w = ("dump", "atoms", "bridges", "dumps")
    out.append(Case("grounds", G, setup=remove(D), words=w, note="no dumps folder"))
    out.append(Case("grounds", G, setup=chain(remove(D), mkdir(D)), words=w, note="an empty dumps folder"))
    out.append(Case("grounds", G, setup=on_first("atoms", link_inside), words=("link",) + w, note="atoms dump a link inside the run"))
    out.append(Case("grounds", G, setup=on_first("atoms", link_outside), words=("link", "outside") + w,
                    note="atoms dump a link outside"))
    out.append(Case("grounds", G, setup=on_first("bridges", link_outside), words=("link", "outside") + w,
                    note="bridges dump a link outside"))
    out.append(Case("grounds", G, setup=symlink(D, "{SB}/outside"), words=("link", "outside") + w,
                    note="dumps folder a link"))
    for what, act in (("truncated", half), ("empty", empty), ("garbage", garbage), ("a directory", as_dir),
                      ("NaN coordinates", nan_coords)):
        out.append(Case("grounds", G, setup=on_first("atoms", act), words=w, note=f"atoms dump {what}"))
    out.append(Case("grounds", G, setup=on_first("bridges", half), words=w, note="bridges dump truncated"))
    out.append(Case("grounds", G, setup=on_first("atoms", as_fifo), words=w, timeout=60, note="atoms dump a FIFO"))
    out.append(Case("grounds", G, setup=keep_three, words=w + ("grounds need",), note="three dumps"))
    out.append(Case("grounds", ["grounds", "{SB}/ref/paper72"], needs=("p72",), words=("paper72", "fit.json", "reference", "dem")))
    out.append(Case("grounds", ["grounds", str(P72)], needs=(), words=("paper72", "fit.json", "reference", "dem"),
                    note="the shipped reference itself"))
    out.append(Case("grounds", G, setup=remove("runs/tiny/cg/fit.json"), words=("fit.json",)))
    out.append(Case("grounds", G, setup=remove("runs/tiny/cg"), words=("fit.json", "cg")))
    out.append(Case("grounds", G, setup=remove("runs/tiny/dem/run.json"), words=("run.json",)))
    for what, a, b in (("dt missing", '"dt":', '"dt_x":'), ("dt text", '"dt": ', '"dt": "abc", "dt_old": ')):
        out.append(Case("grounds", G, setup=sed("runs/tiny/dem/run.json", a, b), words=("run.json", "dt"), note=what))
    out.append(Case("grounds", G, setup=edit_json("runs/tiny/dem/run.json", lambda d: d.update(dt=-1.0)),
                    words=("run.json", "dt"), note="dt negative"))
    out.append(Case("grounds", G, setup=edit_json("runs/tiny/dem/run.json", lambda d: d.update(dt=0)),
                    words=("run.json", "dt"), note="dt zero"))
    out.append(Case("grounds", G, setup=write("runs/tiny/laws", "x"), words=("laws",)))
    out.append(Case("grounds", G, setup=mkdir("runs/tiny/laws/grounds.json"), words=("grounds.json",)))
    out.append(Case("grounds", G, setup=symlink("runs/tiny/laws", "{SB}/outside"), words=("laws", "link")))
    out.append(Case("grounds", ["grounds", "nope"], needs=(), words=("nope",)))
    out.append(Case("grounds", G, expect="ok", outputs=GO, check=ok))
    out.append(Case("grounds", G + ["--json"], expect="ok", outputs=GO,
                    check=all_of(ok, stdout_json(lambda d: d["schema"] == "wetshear-grounds/1"))))
    out.append(Case("grounds", ["grounds", "{SB}/runs/tiny"], expect="ok", outputs=GO, check=ok))
    out.append(Case("grounds", ["grounds", "{SB}/runs/link"], setup=symlink("runs/link", "{SB}/runs/tiny"),
                    expect="any", outputs=GO, check=ok, words=("link",)))
    out.append(Case("grounds", ["grounds", "{SB}/elsewhere/tiny"], setup=copy_run("runs/tiny", "elsewhere/tiny"),
                    expect="any", outputs=("elsewhere/tiny/laws/",),
                    check=json_at("elsewhere/tiny/laws/grounds.json"), words=("outside the runs root",)))
    return out


def closure_fit_cases() -> list[Case]:
    out = []
    F = ["closure", "fit"]
    DS = "{SB}/design/sweep.json"
    OAT = ["--sweep", "{SB}/design/oat.json"]
    OUT = ["--out", "{SB}/out/clo"]
    dn = ("design",)

    def cf(setup, note, words=("sweep.json", "design", "--design"), extra=(), timeout=300):
        out.append(Case("closure-fit", F + ["--design", DS] + OAT + OUT + list(extra), needs=dn, setup=setup,
                        words=words, note=note, timeout=timeout))

    J = "design/sweep.json"
    out.append(Case("closure-fit", F + OAT + OUT, needs=dn, words=("oat.json", "base"),
                    note="the default design (the shipped validation/closure/sweep.json, around demo) with a sweep around tiny"))
    out.append(Case("closure-fit", F + ["--design", "{SB}/design/none.json"] + OAT + OUT, needs=dn, words=("none.json",)))
    out.append(Case("closure-fit", F + ["--design", "{SB}/design"] + OAT + OUT, needs=dn, words=("design",), note="a directory"))
    out.append(Case("closure-fit", F + ["--design", "{SB}/design/fifo.json"] + OAT + OUT, needs=dn,
                    setup=fifo("design/fifo.json"), words=("fifo.json",), timeout=60))
    out.append(Case("closure-fit", F + ["--design", "/dev/null"] + OAT + OUT, needs=dn, words=("/dev/null",)))
    cf(write(J, ""), "empty")
    cf(write(J, "{"), "not JSON")
    cf(write(J, "[]"), "a list")
    cf(write(J, "{}"), "no design")
    cf(write(J, b"\xff\xfe\x00"), "not UTF-8")
    cf(truncate(J), "truncated")
    cf(lambda sb: shutil.copy(ROOT / "validation" / "sensitivity" / "sweep.json", sb / J), "a one-at-a-time sweep.json")
    cf(edit_json(J, lambda d: d.update(design="lhs")), "design a string")
    cf(edit_json(J, lambda d: d["design"].pop("ranges")), "no ranges")
    cf(edit_json(J, lambda d: d["design"].update(ranges=[])), "ranges empty")
    cf(edit_json(J, lambda d: d["design"].update(ranges="friction")), "ranges a string")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].update(lo="a")), "lo text")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].update(lo=1.0, hi=1.0)), "lo == hi")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].update(lo=1.0, hi=0.3)), "lo > hi")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].update(lo=0.0)), "log with lo 0")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].update(lo=-1.0)), "log with lo < 0")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].pop("parameter")), "a range without parameter")
    cf(edit_json(J, lambda d: d["design"]["ranges"][0].update(lo=None)), "lo null")
    cf(write(J, '{"base": "tiny", "design": {"ranges": [{"parameter": "contact.friction", "lo": NaN, "hi": 1, "log": false}]}, "points": []}'),
       "lo NaN")
    cf(edit_json(J, lambda d: d.pop("points")), "no points")
    cf(edit_json(J, lambda d: d.update(points={})), "points an object")
    cf(edit_json(J, lambda d: d["points"][0].pop("value")), "a point without value")
    cf(edit_json(J, lambda d: d["points"][0].update(value=[1, 2])), "a point's value a list")
    cf(edit_json(J, lambda d: d["points"][0].pop("values")), "a point without values")
    cf(edit_json(J, lambda d: d["points"][0].update(values={"C_liq_field": ["a", "b"]})), "scores text")
    cf(edit_json(J, lambda d: d["points"][0].update(values={"C_liq_field": 5})), "scores a number")
    cf(edit_json(J, lambda d: d["points"][0].update(values=[1])), "values a list")
    cf(edit_json(J, lambda d: d.update(points=d["points"][:3])), "three points")
    cf(edit_json(J, lambda d: d.update(points=["x"] * 3)), "points strings")
    cf(edit_json(J, lambda d: d.pop("base")), "no base")
    cf(edit_json(J, lambda d: d.update(base=5)), "base a number", words=("base", "sweep.json", "design"))
    cf(write("design/oat.json", "[1]"), "--sweep a list", words=("oat.json",))
    cf(write("design/oat.json", json.dumps({"base": "demo", "base_values": {}, "points": []})), "--sweep of another base",
       words=("oat.json", "base"))
    cf(write("design/oat.json", json.dumps({"base": "tiny", "base_values": [], "points": []})), "--sweep base_values a list",
       words=("oat.json", "base_values"))
    cf(write("design/oat.json", json.dumps({"base": "tiny", "base_values": {"contact.friction": 0.5},
                                             "points": [{"name": "p", "value": 0.4}]})),
       "--sweep a point without parameter", words=("oat.json", "parameter"))
    cf(lambda sb: (sb / "design" / "oat.json").write_text((sb / J).read_text()), "a design as --sweep",
       words=("oat.json", "base_values", "one-at-a-time"))
    cf(chain(lambda sb: shutil.copy(sb / J, sb / "design" / "sweep2.json"),
             edit_json("design/sweep2.json", lambda d: d["design"]["ranges"][0].update(hi=2.0))),
       "two designs, other boxes", words=("sweep2.json", "box"), extra=["--design", "{SB}/design/sweep2.json"])
    out.append(Case("closure-fit", F + ["--design", DS] + OAT + ["--out", "{SB}/out/file"], needs=dn,
                    setup=write("out/file", "x"), words=("--out", "file")))
    out.append(Case("closure-fit", F + ["--design", DS] + OAT + ["--out", "{SB}/out/file/sub"], needs=dn,
                    setup=write("out/file", "x"), words=("--out", "file"), timeout=300))
    out.append(Case("closure-fit", F + ["--design", DS] + OAT + ["--out", "{SB}/out/clo"], needs=dn, full_out=True,
                    words=("out", "space", "write"), timeout=300, note="--out on a full file system"))
    out.append(Case("closure-fit", F + ["--design", DS] + OAT, needs=dn, ro=True, words=("Read-only",), timeout=300,
                    note="default --out in a read-only runs root"))
    def one_seed(d):
        for pt in d["points"]:
            pt["values"] = {k: v[:1] for k, v in pt["values"].items()}
        d["seeds"] = [1]
    out.append(Case("closure-fit", F + ["--design", DS] + OAT + OUT, needs=dn, expect="ok", outputs=("out/clo",), timeout=400,
                    setup=edit_json(J, one_seed), note="a design of one seed a point",
                    check=json_at("out/clo/closure.json", lambda d: d["targets"]["C_liq_field"]["seed_sigma"] is None)))
    out.append(Case("closure-fit", F + ["--design", DS] + OAT + OUT, needs=dn, expect="ok", outputs=("out/clo",), timeout=400,
                    check=all_of(json_at("out/clo/closure.json", lambda d: d["schema"] == "wetshear-closure/1"),
                                 lambda sb, proc: None if (sb / "out" / "clo" / "closure.png").is_file() else "no closure.png")))
    return out


def closure_predict_cases() -> list[Case]:
    out = []
    P = ["closure", "predict"]
    C = ["--closure", CLOSURE]
    cn = ("closure",)
    CJ = "closure/closure.json"
    ok = stdout_json(lambda d: finite(d["prediction"]["C_liq_field"]["value"]))
    out.append(Case("closure-predict", P + ["tiny"] + C + ["--json"], needs=cn, expect="ok", check=ok))
    out.append(Case("closure-predict", P + ["tiny"] + C, needs=cn, expect="ok", check=stdout_has("C_liq_field")))
    for scene, w in (("nope", ("nope",)), ("", ("scene",)), ("{SB}/out/x.toml", ("x.toml",)), ("{SB}/out", ("out",)),
                     ("a" * 300, ("a" * 30,)), ("tiny\x01", ("tiny",)), ("../tiny", ("tiny",)), ("/etc/passwd", ("passwd",)),
                     ("{SB}/outside/secret.txt", ("secret.txt",)), ("-x", ("-x", "argument", "SCENE"))):
        out.append(Case("closure-predict", P + [scene] + C, needs=cn, words=w, note=f"scene {scene[:20]!r}"))
    out.append(Case("closure-predict", P + ["{SB}/out/bad.toml"] + C, needs=cn, setup=write("out/bad.toml", "[[[ not toml"),
                    words=("bad.toml",)))
    out.append(Case("closure-predict", P + ["{SB}/out/fifo.toml"] + C, needs=cn, setup=fifo("out/fifo.toml"),
                    words=("fifo.toml",), timeout=60))
    out.append(Case("closure-predict", P + ["{SB}/out/m.toml"] + C, needs=cn,
                    setup=scene_toml("out/m.toml", {"friction = 0.5": "friction = 0.1"}), words=("outside", "friction")))
    out.append(Case("closure-predict", P + ["{SB}/out/m.toml"] + C + ["--extrapolate", "--json"], needs=cn, expect="ok",
                    setup=scene_toml("out/m.toml", {"friction = 0.5": "friction = 0.1"}),
                    check=stdout_json(lambda d: d["warnings"] and d["warnings"][0].startswith("extrapolation"))))
    out.append(Case("closure-predict", P + ["{SB}/out/m.toml"] + C, needs=cn,
                    setup=scene_toml("out/m.toml", {"restitution = 0.5": "restitution = 0.6"}),
                    words=("restitution", "not fitted")))
    out.append(Case("closure-predict", P + ["{SB}/out/m.toml"] + C, needs=cn,
                    setup=scene_toml("out/m.toml", {"friction = 0.5": "friction = -0.5"}),
                    words=("friction", "m.toml")))
    out.append(Case("closure-predict", P + ["{SB}/out/m.toml"] + C, needs=cn,
                    setup=scene_toml("out/m.toml", {"friction = 0.5": "friction = nan"}),
                    words=("friction", "m.toml")))
    out.append(Case("closure-predict", P + ["{SB}/out/m.toml"] + C + ["--json"], needs=cn, expect="ok", check=ok,
                    setup=scene_toml("out/m.toml", {"seed = 1": "seed = 7"}), note="a seed is no material"))
    # demo's material is tiny's (only the cell and the times differ): the tiny closure predicts it
    out.append(Case("closure-predict", P + ["demo"] + C + ["--json"], needs=cn, expect="ok", check=ok))
    out.append(Case("closure-predict", P + ["paper72_poly"] + C, needs=cn, words=("size_distribution", "not fitted")))
    out.append(Case("closure-predict", P + ["tiny", "--json"], needs=(), expect="any", words=("closure",),
                    check=stdout_json(lambda d: d["closure"].endswith("closure.json")),
                    note="no --closure: the shipped validation/closure/closure.json, else RUNS_ROOT/closure"))
    out.append(Case("closure-predict", P + ["tiny", "--closure", "{SB}/closure/none.json"], needs=cn, words=("none.json",)))
    out.append(Case("closure-predict", P + ["tiny", "--closure", "{SB}/closure"], needs=cn, words=("closure",)))
    out.append(Case("closure-predict", P + ["tiny", "--closure", "{SB}/closure/fifo.json"], needs=cn,
                    setup=fifo("closure/fifo.json"), words=("fifo.json",), timeout=60))
    out.append(Case("closure-predict", P + ["tiny", "--closure", "/dev/zero"], needs=cn, words=("/dev/zero",),
                    timeout=60, as_limit=3 << 30))
    out.append(Case("closure-predict", P + ["tiny", "--closure", "{SB}/closure/loop.json"], needs=cn,
                    setup=symlink("closure/loop.json", "{SB}/closure/loop.json"), words=("loop.json",)))
    out.append(Case("closure-predict", P + ["tiny", "--closure", "x" * 5000], needs=cn, words=("x" * 20,)))
    tampered = {
        "empty": write(CJ, ""), "truncated": truncate(CJ), "truncated to 99 %": truncate(CJ, 0.99),
        "not JSON": write(CJ, "{"), "a list": write(CJ, "[]"), "not UTF-8": write(CJ, b"\xff\xfe"),
        "a number edited": edit_json(CJ, lambda d: d["targets"]["C_liq_field"]["y"].__setitem__(0, 9.0)),
        "sha256 removed": edit_json(CJ, lambda d: d.pop("sha256")),
        "sha256 a number": edit_json(CJ, lambda d: d.update(sha256=5)),
        "another schema": edit_json(CJ, lambda d: d.update(schema="wetshear-closure/2"), reseal=True),
        "no schema": edit_json(CJ, lambda d: d.pop("schema")),
        "a law trial": lambda sb: shutil.copy(ROOT / "validation" / "laws" / "paper72_laws.json", sb / CJ),
        "a NaN token": lambda sb: (sb / CJ).write_text((sb / CJ).read_text().replace('"seed_sigma": ', '"seed_sigma": NaN, "x": ', 1)),
    }
    for what, setup in tampered.items():
        out.append(Case("closure-tampered", P + ["tiny"] + C, needs=cn, setup=setup, words=("closure.json",), note=what))
    forged = {
        "targets a list": lambda d: d.update(targets=[1]),
        "a target a string": lambda d: d["targets"].update(C_liq_field="x"),
        "X ragged": lambda d: d["targets"]["C_liq_field"]["X"].__setitem__(0, [0.5]),
        "X empty": lambda d: d["targets"]["C_liq_field"].update(X=[], y=[]),
        "theta short": lambda d: d["targets"]["C_liq_field"].update(theta=[0.0]),
        "theta text": lambda d: d["targets"]["C_liq_field"].update(theta=["a", "b", "c", "d"]),
        "y text": lambda d: d["targets"]["C_liq_field"]["y"].__setitem__(0, "a"),
        "kind unknown": lambda d: d["targets"]["C_liq_field"].update(kind="cubic"),
        "seed_sigma text": lambda d: d["targets"]["C_liq_field"].update(seed_sigma="x"),
        "box missing": lambda d: d.pop("box"),
        "box empty": lambda d: d.update(box=[]),
        "box lo > hi": lambda d: d["box"][0].update(lo=2.0, hi=1.0),
        "box lo = hi": lambda d: d["box"][0].update(lo=1.0, hi=1.0),
        "box log lo 0": lambda d: d["box"][0].update(lo=0.0),
        "box unknown key": lambda d: d["box"][0].update(parameter="contact.nope"),
        "box key twice": lambda d: d["box"].__setitem__(1, dict(d["box"][0])),
        "base unknown": lambda d: d.update(base="nope"),
        "base missing": lambda d: d.pop("base"),
        "base a path": lambda d: d.update(base="/etc/passwd"),
        "targets empty": lambda d: d.update(targets={}),
        "X wider than the box": lambda d: d["targets"]["C_liq_field"].update(
            X=[row + [0.5] for row in d["targets"]["C_liq_field"]["X"]]),
    }
    for what, fn in forged.items():
        out.append(Case("closure-forged", P + ["tiny"] + C, needs=cn, setup=edit_json(CJ, fn, reseal=True),
                        words=("closure.json",), note=what))
    # what a design of one seed a point writes (no seed sigma: null) predicts
    out.append(Case("closure-forged", P + ["tiny"] + C + ["--json"], needs=cn, expect="ok", check=ok,
                    setup=edit_json(CJ, lambda d: [t.update(seed_sigma=None) for t in d["targets"].values()], reseal=True),
                    note="seed_sigma null (a design of one seed a point)"))
    return out


def forecast_closure_cases() -> list[Case]:
    out = []
    F = ["forecast", "tiny", "--closure", CLOSURE]
    cn = ("tiny", "closure")
    CJ = "closure/closure.json"
    ok = json_at("runs/tiny/forecast/forecast_closure.json", lambda d: finite(d["C_liq"]) and d["closure"]["scene"] == "tiny")
    out.append(Case("forecast-closure", F, needs=cn, expect="ok", outputs=FC_OUT, check=ok))
    out.append(Case("forecast-closure", F + ["--json"], needs=cn, expect="ok", outputs=FC_OUT,
                    check=all_of(ok, stdout_json(lambda d: "closure" in d))))
    for extra, w in ((["--calibrate-until", "3"], "--calibrate-until"), (["--calibrate-on", "tiny"], "--calibrate-on"),
                     (["--law", "immobile"], "--law"), (["--param", "f_immobile=0.1"], "--law"), (["--law", "auto"], "--law"),
                     (["--estimator", "drain"], "--estimator"), (["--band", "run"], "--band"),
                     (["--bootstrap", "5"], "--bootstrap")):
        out.append(Case("forecast-closure", F + extra, needs=cn, words=(w, "--closure"), note=" ".join(extra)))
    for u in ("nan", "-1", "0", "1e300", "1e5"):
        out.append(Case("forecast-closure", F + ["--until", u], needs=cn, words=("--until",)))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json(CJ, lambda d: d["targets"]["C_liq_field"]["y"].__setitem__(0, 1.0)),
                    words=("closure.json", "sha256")))
    out.append(Case("forecast-closure", F, needs=cn, setup=truncate(CJ), words=("closure.json",)))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json(CJ, lambda d: d.update(schema="x"), reseal=True),
                    words=("closure.json",)))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json(CJ, lambda d: d.update(targets=[]), reseal=True),
                    words=("closure.json",), note="forged: targets a list"))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json(CJ, lambda d: d["targets"].pop("W_z3.6"), reseal=True),
                    words=("closure.json", "W(3.6)", "W_z3.6"), note="forged: no W(3.6)"))
    out.append(Case("forecast-closure", ["forecast", "tiny", "--closure", "{SB}/closure_demo/closure.json"],
                    needs=("tiny", "closure_demo"), expect="ok", outputs=FC_OUT, check=ok,
                    note="a closure around demo, whose material is tiny's"))
    out.append(Case("forecast-closure", ["forecast", "tiny", "--closure"], needs=("tiny",), words=("closure",),
                    expect="any", outputs=FC_OUT, note="--closure without FILE: the shipped closure (else a refusal)",
                    check=json_at("runs/tiny/forecast/forecast_closure.json",
                                  lambda d: d["closure"]["file"].endswith("closure.json"))))
    out.append(Case("forecast-closure", ["forecast", "tiny", "--closure", "{SB}/closure/none.json"], needs=cn,
                    words=("none.json",)))
    out.append(Case("forecast-closure", ["forecast", "{SB}/ref/paper72", "--closure", CLOSURE], needs=("p72", "closure"),
                    expect="ok", outputs=("runs/paper72",), note="paper72's material is tiny's",
                    check=json_at("runs/paper72/forecast/forecast_closure.json", lambda d: d["closure"]["scene"] == "paper72")))
    out.append(Case("forecast-closure", F, needs=cn, setup=remove("runs/tiny/cg/fit.json"), words=("fit.json",)))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json("runs/tiny/dem/run.json", lambda d: d.update(scene=None)),
                    words=("run.json", "scene")))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json("runs/tiny/dem/run.json", lambda d: d.update(scene="nope")),
                    words=("run.json", "scene", "nope")))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json("runs/tiny/dem/run.json", lambda d: d.update(scene="../../x")),
                    words=("run.json", "scene", "x")))
    out.append(Case("forecast-closure", F, needs=cn, setup=edit_json("runs/tiny/dem/run.json", lambda d: d.update(H=-1.0)),
                    words=("run.json", "H", "height")))
    out.append(Case("forecast-closure", F, needs=cn, setup=symlink("runs/tiny/forecast", "{SB}/outside"),
                    words=("forecast", "link")))
    out.append(Case("forecast-closure", F + ["--extrapolate"], needs=cn, expect="ok", outputs=FC_OUT, check=ok))
    return out


def sweep_cases() -> list[Case]:
    out = []
    def swok(dirname, n):
        def check(sb, proc):
            scenes = list((sb / "runs" / dirname).rglob("*.toml"))
            if len(scenes) != n:
                return f"{len(scenes)} scenes in runs/{dirname}, want {n}"
            if not (sb / "out" / "slurm" / "sweep.sbatch").is_file():
                return "no sweep.sbatch"
            jobs = (sb / "out" / "slurm" / "jobs.txt").read_text().splitlines()
            return None if len(jobs) == n else f"{len(jobs)} jobs, want {n}"
        return check

    R = ["--range", "friction=0.3:1.0"]
    for d in ["lhs", "lhs:", ":8", "LHS:8", "halton:8", "lhs:8:1", "lhs:abc", "lhs:-1", "lhs:0", "lhs:1e3", "lhs:4097",
              "lhs:99999999999999999999", "sobol:12", "sobol:0", "sobol:3", "sobol:1", "lhs: 8", "", "lhs:3",
              "lhs:\u0968", "sobol:4096x", "lhs:8,lhs:8"]:
        out.append(Case("sweep-design", SWEEP + ["--design", d] + R, needs=(), words=("--design",), note=f"design {d!r}"))
    for r in ["friction=1.0:0.3", "friction=0.5:0.5", "friction=0:1:log", "friction=-1:1:log", "friction=nan:1",
              "friction=0.3:inf", "nope=0:1", "friction=-1:0.5", "restitution=0.5:1.5", "friction=0.3:1.0:lin",
              "friction=0.3", "friction", "=0.3:1", "friction=0.3:1.0:log:x", "friction=0.3:1.0:LOG",
              "friction=1e-300:1e300:log", "seed=1:5", "dump_interval_s=0.1:0.3", "fill_height_dp=4:8", "model=1:2",
              "friction=0.3:1e400", "friction= 0.3 : 1.0", "contact.nope=0:1", "nope.friction=0:1", "friction=0x1:2",
              "surface_tension_N_m=0:0.02", "shear_duration_s=1:3", "seed=1:2:log"]:
        valid = r in ("friction= 0.3 : 1.0", "fill_height_dp=4:8", "surface_tension_N_m=0:0.02")
        out.append(Case("sweep-range", SWEEP + ["--design", "lhs:8", "--range", r], needs=(),
                        expect="any" if valid else "refuse", outputs=("runs/tiny-lhs8-d1", "out/slurm"),
                        check=swok("tiny-lhs8-d1", 8) if valid else None,
                        words=("--range", r.partition("=")[0] or "KEY", "scene"), note=f"range {r!r}"))
    two = ["--design", "lhs:8", "--range", "friction=0.3:1.0", "--range", "contact.friction=0.4:0.9"]
    out.append(Case("sweep-range", SWEEP + two, needs=(), words=("twice",)))
    out.append(Case("sweep-range", SWEEP + ["--design", "lhs:8", "--range", "friction=0.3:1.0", "--range", "friction=0.3:1.0"],
                    needs=(), words=("twice",)))
    out.append(Case("sweep-range", SWEEP + ["--design", "lhs:8"], needs=(), words=("--range",)))
    for h in ["-1", "4097", "1000000000000", "1.5", "x"]:
        out.append(Case("sweep-design", SWEEP + ["--design", "lhs:4", "--holdout", h] + R, needs=(), words=("--holdout",)))
    for s in ["-1", "4294967296", "1" + "0" * 30, "x", "1.5"]:
        out.append(Case("sweep-design", SWEEP + ["--design", "lhs:4", "--design-seed", s] + R, needs=(),
                        words=("--design-seed",)))
    out.append(Case("sweep-design", SWEEP + ["--design", "lhs:4", "--vary", "friction=0.4,0.6"] + R, needs=(),
                    words=("--vary",)))
    out.append(Case("sweep-design", SWEEP + ["--vary", "friction=0.4,0.6"] + R, needs=(), words=("--range",)))
    out.append(Case("sweep-design", SWEEP + ["--vary", "friction=0.4,0.6", "--holdout", "2"], needs=(), words=("--holdout",)))
    E = ["sweep", "tiny", "--design", "lhs:4"] + R
    out.append(Case("sweep-slurm", E + ["--emit-slurm", "{SB}/out/file"], needs=(), setup=write("out/file", "x"),
                    words=("--emit-slurm", "file")))
    out.append(Case("sweep-slurm", E + ["--emit-slurm", "{SB}/out/file/sub"], needs=(), setup=write("out/file", "x"),
                    words=("--emit-slurm", "file")))
    out.append(Case("sweep-slurm", E + ["--emit-slurm", ""], needs=(), words=("--emit-slurm",)))
    out.append(Case("sweep-slurm", E + ["--emit-slurm", "{SB}/out/slurm"], needs=(), ro=True, words=("Read-only",)))
    out.append(Case("sweep-slurm", E + ["--emit-slurm", "{SB}/out/slurm"], needs=(), full_out=True,
                    words=("slurm", "space", "write")))
    out.append(Case("sweep-slurm", E + ["--emit-slurm", "{SB}/out/slurm"], needs=(), setup=symlink("runs/tiny-lhs4-d1", "{SB}/outside"),
                    words=("tiny-lhs4-d1", "outside", "link")))

    out.append(Case("sweep-design", SWEEP + ["--design", "lhs:4"] + R, needs=(), expect="ok",
                    outputs=("runs/tiny-lhs4-d1", "out/slurm"), check=swok("tiny-lhs4-d1", 4)))
    out.append(Case("sweep-design", SWEEP + ["--design", "sobol:8", "--range", "friction=0.3:1.0:log",
                                             "--range", "surface_tension_N_m=0.01:0.04:log", "--holdout", "2",
                                             "--design-seed", "7"],
                    needs=(), expect="ok", outputs=("runs/tiny-sobol8-d7", "out/slurm"), check=swok("tiny-sobol8-d7", 10)))
    # restitution moves t_c and with it the dump-interval rounding of fill and settle: a point may break tiny's rule
    out.append(Case("sweep-design", SWEEP + ["--design", "sobol:8", "--range", "friction=0.3:1.0:log",
                                             "--range", "restitution=0.5:0.8", "--holdout", "2", "--design-seed", "7"],
                    needs=(), expect="any", outputs=("runs/tiny-sobol8-d7", "out/slurm"), check=swok("tiny-sobol8-d7", 10),
                    words=("point", "time.")))
    return out


HOSTILE_RUNS = ["a" * 300, "a/" * 150, "tiny\x01", "tiny\n", "tiny\t", " tiny", "tiny ", "..", ".", "/", "~",
                "$(touch {SB}/out/pwned)", "t*", "t\u00efny", "\u2400", "\\0", "%00", "{SB}/runs/loop", "{SB}/runs/la",
                "{SB}/runs/outlink", "{SB}/runs/tiny/dem/run.json", "-tiny"]


def run_arg_cases() -> list[Case]:
    out = []
    setup = chain(symlink("runs/loop", "{SB}/runs/loop"), symlink("runs/la", "{SB}/runs/lb"), symlink("runs/lb", "{SB}/runs/la"),
                  symlink("runs/outlink", "{SB}/outside"))
    cmds = {"laws": lambda r: ["laws", r, "--calibrate-until", "3", "--laws", "paper", "--bootstrap", "0"],
            "grounds": lambda r: ["grounds", r],
            "calibrate": lambda r: ["calibrate", r, "--estimators", "field", "--bootstrap", "0", "--law", "immobile",
                                    "--param", "f_immobile=0.2"],
            "forecast-law": lambda r: ["forecast", r, "--calibrate-until", "3", "--bootstrap", "0", "--law", "grain",
                                       "--param", "r_grain=0.5"],
            "forecast-closure": lambda r: ["forecast", r, "--closure", CLOSURE],
            "laws-second": lambda r: ["laws", "tiny", r, "--calibrate-until", "3", "--laws", "paper", "--bootstrap", "0"]}
    for name, mk in cmds.items():
        for r in HOSTILE_RUNS:
            if name == "laws-second" and r in ("..", ".", "/", "~", "-tiny"):
                continue
            out.append(Case("run-arg", mk(r), needs=("tiny", "closure"), setup=setup,
                            words=(r.replace("{SB}", "")[:12].strip() or "RUN", "RUN", "run", "argument", "path",
                                   "loop", "scene", "outside"),
                            note=f"{name} {r[:24]!r}"))
    return out


def ro_cases() -> list[Case]:
    w = ("Read-only",)
    out = [
        Case("read-only", ["laws", "tiny", "--calibrate-until", "3", "--laws", "paper", "--bootstrap", "0"], ro=True, words=w),
        Case("read-only", ["grounds", "tiny"], ro=True, words=w),
        Case("read-only", CAL + ["--law", "immobile", "--param", "f_immobile=0.2"], ro=True, words=w),
        Case("read-only", FC + ["--law", "grain", "--param", "r_grain=0.5"], ro=True, words=w),
        Case("read-only", ["forecast", "tiny", "--closure", CLOSURE], needs=("tiny", "closure"), ro=True, words=w),
        Case("read-only", CAL + ["--law", "auto"], needs=("tiny", "laws_tiny"), ro=True, words=w + ("selects no law",)),
        Case("read-only", ["forecast", "{SB}/ref/paper72", "--calibrate-until", "20", "--bootstrap", "0", "--law", "immobile",
                           "--param", "f_immobile=0.1"], needs=("p72",), ro=True, words=w),
        Case("read-only", ["laws", "{SB}/ref/paper72", "--calibrate-until", "20", "--laws", "paper", "--bootstrap", "0"],
             needs=("p72",), ro=True, words=w),
        Case("read-only", TRADE + ["--laws", "paper,immobile"], ro=True, words=w),
        Case("read-only", ["closure", "predict", "tiny", "--closure", CLOSURE, "--json"], needs=("closure",), ro=True,
             expect="ok", check=stdout_json()),
    ]
    return out


def full_cases() -> list[Case]:
    w = ("space", "full", "write", "No space")
    return [
        Case("full-disk", ["grounds", "tiny"], full=True, words=w),
        Case("full-disk", ["laws", "tiny", "--calibrate-until", "3", "--laws", "paper", "--bootstrap", "0"], full=True, words=w),
        Case("full-disk", ["forecast", "tiny", "--closure", CLOSURE], needs=("tiny", "closure"), full=True, words=w),
        Case("full-disk", CAL + ["--law", "immobile", "--param", "f_immobile=0.2"], full=True, words=w),
        Case("full-disk", FC + ["--law", "grain", "--param", "r_grain=0.5"], full=True, words=w),
        Case("full-disk", ["sweep", "tiny", "--design", "lhs:4", "--range", "friction=0.3:1.0", "--emit-slurm",
                           "{SB}/out/slurm"], needs=(), full=True, words=w),
    ]


def memory_cases() -> list[Case]:
    w = ("--bootstrap", "memory")
    return [
        Case("memory", ["laws", "tiny", "--calibrate-until", "3", "--laws", "paper", "--bootstrap", "10000"],
             expect="any", as_limit=3 << 30, outputs=LAWS_OK, check=LAWS_CHECK, timeout=900, words=w),
        Case("memory", FC + ["--law", "immobile", "--param", "f_immobile=0.2", "--bootstrap", "100000000"], words=w),
        Case("memory", CAL + ["--law", "grain", "--param", "r_grain=0.5", "--bootstrap", "100000000"], words=w),
        Case("memory", ["forecast", "tiny", "--closure", CLOSURE], needs=("tiny", "closure"), as_limit=1 << 30,
             expect="any", outputs=FC_OUT, check=json_at("runs/tiny/forecast/forecast_closure.json"), words=("memory", "Memory")),
        # --until 2e4: ~5 GB of output times, within the machine's memory, beyond a 3 GB address-space limit
        Case("memory", FC + ["--until", "2e4"], as_limit=3 << 30, words=("--until", "memory"), expect="any",
             outputs=FC_OUT, check=fc_ok("forecast_T3.json"), note="ulimit -v 3 GB"),
        Case("memory", ["forecast", "tiny", "--closure", CLOSURE, "--until", "2e4"], needs=("tiny", "closure"),
             as_limit=3 << 30, words=("--until", "memory"), expect="any", outputs=FC_OUT,
             check=json_at("runs/tiny/forecast/forecast_closure.json"), note="ulimit -v 3 GB"),
        Case("memory", ["closure", "predict", "tiny", "--closure", CLOSURE], needs=("closure",), as_limit=1 << 30,
             expect="any", check=stdout_has("C_liq_field"), words=("memory", "Memory")),
    ]


def all_cases() -> list[Case]:
    return (law_name_cases() + param_cases() + auto_cases() + prior_cases() + laws_cases() + grounds_cases()
            + closure_fit_cases() + closure_predict_cases() + forecast_closure_cases() + sweep_cases() + run_arg_cases()
            + ro_cases() + full_cases() + memory_cases())


# ----------------------------------------------------------------------------- main

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs-root", required=True, type=Path, help="a folder of the probe's own (made; its stage/ is reused)")
    ap.add_argument("--only", default=None, help="comma-separated classes")
    ap.add_argument("--cases", default=None, help="comma-separated case numbers")
    ap.add_argument("--from", dest="first", type=int, default=0, help="start at this case number")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    ap.add_argument("--json", type=Path, default=None, help="write every result to this file")
    ap.add_argument("--keep", action="store_true", help="keep the sandboxes of the failing cases")
    a = ap.parse_args()
    if os.geteuid() != 0:
        print("hostile_probe_r3: warning: not root: the read-only and full-disk cases are skipped", file=sys.stderr)
    cases = all_cases()
    picked = list(enumerate(cases))
    if a.only:
        keep = set(a.only.split(","))
        picked = [(i, c) for i, c in picked if c.cls in keep]
    if a.cases:
        keep = {int(x) for x in a.cases.split(",")}
        picked = [(i, c) for i, c in picked if i in keep]
    picked = [(i, c) for i, c in picked if i >= a.first]
    if a.list:
        for i, c in picked:
            print(i, c.cls, c.expect, fmt(c.argv), c.note)
        print(len(picked), "cases")
        return 0
    root = a.runs_root.resolve()
    stage = root / "stage"
    cases_dir = root / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    build_stage(stage)
    t_stage = time.perf_counter() - t0
    before_checkout = checkout_snap()
    results = []
    t1 = time.perf_counter()
    for n, (i, c) in enumerate(picked):
        try:
            r = run_case(stage, cases_dir, i, c, before_checkout)
        except Exception as exc:     # noqa: BLE001  (the probe's own failure on one case: recorded, the rest run)
            import traceback

            r = {"i": i, "cls": c.cls, "expect": c.expect, "note": c.note, "argv": c.argv, "kind": "PROBE-ERROR",
                 "detail": f"{type(exc).__name__}: {exc}", "stderr": traceback.format_exc()[-2000:]}
            for m in (cases_dir / f"c{i:03d}" / "runs", cases_dir / f"c{i:03d}" / "out"):
                umount(m)
        results.append(r)
        fail = r["kind"] not in ("OK", "SKIP")
        print(f"[{n + 1}/{len(picked)}] #{i} {c.cls:18s} {r['kind']:9s} {r.get('wall_s', 0):6.1f}s "
              f"{fmt(r.get('argv', c.argv))[:150]}" + (f"\n      -> {r['detail']}" if fail else ""), flush=True)
        if not (fail and a.keep):
            sb = cases_dir / f"c{i:03d}"
            shutil.rmtree(sb, ignore_errors=True)
        if r.get("checkout_changed"):
            before_checkout = checkout_snap()
    wall = time.perf_counter() - t1
    by_cls: dict = {}
    for r in results:
        d = by_cls.setdefault(r["cls"], {})
        d[r["kind"]] = d.get(r["kind"], 0) + 1
    print("\n== per class ==")
    for cls, d in by_cls.items():
        print(f"{cls:18s} {sum(d.values()):4d}  " + ", ".join(f"{k} {v}" for k, v in sorted(d.items())))
    fails = [r for r in results if r["kind"] not in ("OK", "SKIP")]
    kinds: dict = {}
    for r in fails:
        kinds[r["kind"]] = kinds.get(r["kind"], 0) + 1
    print("FAIL kinds: " + (", ".join(f"{k} {v}" for k, v in sorted(kinds.items())) or "none"))
    print(f"\n{len(results)} cases, {len(fails)} FAIL, {sum(r['kind'] == 'SKIP' for r in results)} skipped; "
          f"staging {t_stage:.0f} s, cases {wall:.0f} s")
    for r in fails:
        print(f"\nFAIL #{r['i']} [{r['cls']}] {r['kind']}: {fmt(r.get('argv', []))}" + (f"  ({r['note']})" if r["note"] else ""))
        print(f"  rc {r.get('rc')}; {r['detail']}")
        if r.get("stderr"):
            print("  stderr: " + r["stderr"].strip().replace("\n", "\n          ")[-1500:])
    if a.json:
        a.json.write_text(json.dumps({"results": results, "wall_s": wall, "stage_s": t_stage}, indent=1))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
