# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear export RUN DEST`: a finished run's reference data, shipped in the repository.

DEST (validation/SCENE) receives: fields.h5 (workflow.reference.fields: float32, gzip), the
run's fit.json, calibration.json, metrics.json (report/), run.json and complete.json (dem/),
timings/ (the pipeline's stage wall times), figures/ (the report's PNGs), export.json (sizes,
SHA-256, the float32 check) and README.md (how it was made, from the run's records).  Absolute
paths inside the files become repository-relative (runs/SCENE/..., dem_inputs/...).

The float32 check: fit.json and calibration.json are re-derived from the float32 fields.h5
(workflow.reference.rederive) and must agree with the run's own to the tolerances there; the
export fails otherwise, and when DEST would exceed the size limit (20 MB by default).  DEST is
written next to itself and renamed into place (an interrupted export leaves no partial DEST).
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from workflow import layout
from workflow.records import BY_FILE, read_json
from workflow.atomic import dumps, sha256_file
from workflow.errors import UserError
from workflow.reference import provenance
from workflow.reference.fields import write_shipped_fields
from workflow.reference.rederive import rederive_and_compare

LIMIT_BYTES = 20_000_000


def portable_paths(run: Path):
    """A function mapping every absolute path string inside a JSON value to a portable one:
    runs/SCENE/... for the run's files, repository-relative for the repository's, from
    dem_inputs/ or runs/ on for other checkouts, else the bare file name."""
    run = Path(run).resolve()

    def one(s: str) -> str:
        if not (s.startswith("/") and " " not in s):
            return s
        p = Path(s)
        for base, prefix in ((run, Path("runs") / run.name), (layout.ROOT.resolve(), Path("."))):
            try:
                return str(prefix / p.resolve().relative_to(base))
            except ValueError:
                pass
        for marker in ("dem_inputs", "runs"):
            if marker in p.parts:
                return str(Path(*p.parts[p.parts.index(marker):]))
        return p.name

    def walk(v):
        if isinstance(v, dict):
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, list):
            return [walk(x) for x in v]
        return one(v) if isinstance(v, str) else v

    return walk


def _write_json(path: Path, data) -> None:
    path.write_text(dumps(data, indent=2) + "\n")  # NaN/inf -> null


def check_replaceable(dest: Path, run: Path) -> None:
    """UserError unless ``dest`` may be deleted by ``--force``: a folder an earlier export wrote
    (its export.json manifest, workflow.reference.verify) that holds nothing but what that
    manifest lists (and README.md), and none of: the runs root, an ancestor of ``run`` or of the
    runs root, a run folder (holding dem/), the repository itself."""
    from workflow.reference.verify import UNLISTED, read_manifest

    real = Path(dest).resolve()
    guarded = {layout.runs_root().resolve(), layout.ROOT.resolve(), Path.home().resolve(), Path("/")}
    if real in guarded or any(real in g.parents for g in guarded | {Path(run).resolve()}) \
            or real == Path(run).resolve() or (real / "dem").is_dir():
        raise UserError(f"{dest}: is the runs root, a run, the repository or a folder above them; --force "
                        "replaces only a folder an earlier export wrote")
    try:
        man = read_manifest(dest)
    except UserError:
        raise UserError(f"{dest}: exists and holds no export.json of an earlier export; --force replaces only "
                        "a folder `wetshear export` wrote (remove it yourself if you mean it)") from None
    listed = {f["name"] for f in man["files"]} | set(UNLISTED)
    extra = [p for p in sorted(Path(dest).rglob("*")) if (p.is_file() or p.is_symlink())
             and str(p.relative_to(dest)) not in listed]
    if extra:
        raise UserError(f"{extra[0]}: not written by the earlier export of {dest}; --force refuses to delete a "
                        "folder holding other files")


def export_run(run: Path, dest: Path, *, limit_bytes: int = LIMIT_BYTES, force: bool = False,
               pipeline_command: str | None = None, check: bool = True, note: str | None = None) -> dict:
    """Export ``run`` into ``dest`` (see the module docstring); returns the manifest (export.json)."""
    t0 = time.perf_counter()
    run, dest = Path(run), Path(dest)
    if dest.exists() and not force:
        raise UserError(f"{dest}: exists; give --force to replace it")
    if dest.exists():
        check_replaceable(dest, run)     # before anything else: --force never deletes what export did not write
    src = layout.reference_files(run)
    missing = [str(p) for p in src.values() if not p.exists()]
    if missing:
        raise UserError(f"{missing[0]}: missing; finish the run's pipeline (`make validate SCENE=...`) before "
                        "exporting it" + (f" ({len(missing) - 1} more missing)" if len(missing) > 1 else ""))
    if dest.resolve().is_relative_to(run.resolve()):
        raise UserError(f"{dest}: inside the run {run}; export somewhere else")
    port = portable_paths(run)
    records = {name: BY_FILE[name].from_json(p).to_json() for name, p in src.items() if name.endswith(".json")}
    optional = {name: read_json(p, name) for name, p in layout.reference_optional_files(run).items() if p.exists()}
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
    try:
        fields = write_shipped_fields(src["fields.h5"], tmp / "fields.h5", port)
        for name, data in {**records, **optional}.items():
            _write_json(tmp / name, port(data))
        timings = {}
        if layout.timings_dir(run).is_dir():
            (tmp / "timings").mkdir()
            for p in sorted(layout.timings_dir(run).glob("*.json")):
                shutil.copyfile(p, tmp / "timings" / p.name)
                try:
                    timings[p.stem] = float(json.loads(p.read_text())["wall_s"])
                except (ValueError, KeyError, TypeError):
                    pass
        figs = sorted(layout.report_dir(run).glob("*.png"))
        if figs:
            (tmp / "figures").mkdir()
            for p in figs:
                shutil.copyfile(p, tmp / "figures" / p.name)
        check_res = {}
        if check:
            with tempfile.TemporaryDirectory() as where:
                check_res = rederive_and_compare(Path(where), run.name,
                                                 {"fields.h5": tmp / "fields.h5", "run.json": src["run.json"]},
                                                 records["fit.json"], records["calibration.json"])
            bad = [f"{k}: {v['reference']} vs {v['rederived']} (rel {v['rel_diff']}, tol {v['tol']})"
                   for k, v in check_res.items() if not v["ok"]]
            if bad:
                raise UserError(f"{tmp / 'fields.h5'}: the float32 fields do not reproduce the run's numbers: "
                                + "; ".join(bad))
        import h5py
        with h5py.File(src["fields.h5"], "r") as f:
            x, z = f["x"][()], f["z"][()]
            cg = {"window": int(f.attrs.get("window", 0)), "kernel_width_dp": float(f.attrs["kernel_width"]) / records["run.json"]["d_p"],
                  "points_per_dp_x": records["run.json"]["d_p"] / float(x[1] - x[0]),
                  "points_per_dp_z": records["run.json"]["d_p"] / float(z[1] - z[0])}
        manifest = {"scene": run.name, "source": port(str(run.resolve())), "fields": fields, "cg": cg,
                    "float32_check": check_res, "limit_bytes": limit_bytes,
                    "pipeline_command": pipeline_command or f"make validate SCENE={run.name}"}
        commit = provenance.code_commit(records["run.json"].get("scene_file"),
                                        records.get("complete.json", {}).get("code"))
        commit["scene"] = provenance.scene_file_commit(run.name, commit.get("dem_commit"))
        manifest["commit"] = commit
        files = sorted(p for p in tmp.rglob("*") if p.is_file())
        manifest["files"] = [{"name": str(p.relative_to(tmp)), "bytes": p.stat().st_size, "sha256": sha256_file(p)}
                             for p in files]
        manifest["total_bytes"] = sum(f["bytes"] for f in manifest["files"])
        manifest["wall_s"] = time.perf_counter() - t0
        readme = provenance.readme(run.name, records["run.json"], records["complete.json"], records["fit.json"],
                                   records["calibration.json"], records["metrics.json"], timings, manifest, commit,
                                   manifest["pipeline_command"], note)
        (tmp / "README.md").write_text(readme)
        _write_json(tmp / "export.json", manifest)
        total = sum(p.stat().st_size for p in tmp.rglob("*") if p.is_file())
        manifest["total_bytes"] = total
        if total > limit_bytes:
            raise UserError(f"{dest}: the export holds {total / 1e6:.3g} MB, more than the limit "
                            f"{limit_bytes / 1e6:g} MB (coarse-grain on a coarser grid: `wetshear cg RUN --grid NX,NZ`)")
        umask = os.umask(0)
        os.umask(umask)                  # the files follow the umask like every other writer
        for p in tmp.rglob("*"):
            p.chmod((0o777 if p.is_dir() else 0o666) & ~umask)
        tmp.chmod(0o777 & ~umask)
        if dest.exists():
            shutil.rmtree(dest)
        tmp.rename(dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return manifest
