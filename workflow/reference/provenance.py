# SPDX-License-Identifier: GPL-2.0-or-later
"""How a shipped run was made, from its own records: the code commit, the commands, the
machine, the wall times (for validation/SCENE/README.md)."""
from __future__ import annotations

from workflow.code_version import code_record, git as _git   # shared with the DEM runner


def scene_file_commit(scene: str, dem_commit: str | None) -> dict:
    """The last commit that changed dem_inputs/scenes/SCENE.toml, and whether the DEM commit's
    version of that file differs from it (a DEM run from a worktree whose scene file was edited
    before the edit was committed)."""
    rel = f"dem_inputs/scenes/{scene}.toml"
    last = _git("log", "-1", "--format=%H", "--", rel)
    same = None
    if last and dem_commit:
        a, b = _git("show", f"{last}:{rel}"), _git("show", f"{dem_commit}:{rel}")
        same = a == b
    return {"scene_file": rel, "scene_file_commit": last, "scene_file_same_at_dem_commit": same}


def code_commit(scene_file: str | None, recorded: dict | None = None) -> dict:
    """The commit of the code: the one the DEM runner recorded at its start (complete.json
    "code"), else that of the git worktree the DEM's scene file lives in (a DEM run from another
    worktree of this repository, ``git worktree list``), else this checkout's HEAD; with this
    checkout's HEAD at export time and whether its tree had local changes."""
    here = code_record()
    out = {"export_head": here["commit"], "export_tree_clean": here["tree_clean"],
           "dem_commit": here["commit"], "dem_commit_source": "HEAD at export"}
    if recorded and recorded.get("commit"):
        out["dem_commit"] = recorded["commit"]
        out["dem_commit_source"] = ("recorded by the DEM runner at its start (complete.json)"
                                    + ("" if recorded.get("tree_clean") is not False else
                                       ", with local changes to tracked files"))
        out["dem_commit_subject"] = _git("log", "-1", "--format=%s (%ci)", out["dem_commit"])
        return out
    wl = _git("worktree", "list", "--porcelain") or ""
    best = None
    for block in wl.split("\n\n"):
        lines = dict(line.split(" ", 1) for line in block.splitlines() if " " in line)
        wt, c = lines.get("worktree"), lines.get("HEAD")
        if wt and c and scene_file and str(scene_file).startswith(wt.rstrip("/") + "/"):
            if best is None or len(wt) > len(best[0]):
                best = (wt, c)
    if best is not None:
        out["dem_commit"] = best[1]
        out["dem_commit_source"] = "HEAD of the worktree the DEM ran in (git worktree list, at export)"
    subject = _git("log", "-1", "--format=%s (%ci)", out["dem_commit"]) if out["dem_commit"] else None
    out["dem_commit_subject"] = subject
    return out


def _scene_line(commit: dict) -> str:
    sc = commit.get("scene")
    if not sc or not sc.get("scene_file_commit"):
        return ""
    if sc.get("scene_file_same_at_dem_commit") is False:
        return (f" The scene file differs there from its version of commit `{sc['scene_file_commit'][:12]}` "
                f"(the last change of `{sc['scene_file']}`): the DEM ran with an edit committed later; the "
                "values as run are those of run.json.")
    return f" Scene file as of commit `{sc['scene_file_commit'][:12]}`."


def _hms(s) -> str:
    if not isinstance(s, (int, float)):
        return "n/a"
    return f"{s:.0f} s ({s / 3600:.2f} h)" if s >= 600 else f"{s:.3g} s"


def readme(scene: str, rj: dict, cj: dict, fit: dict, cal: dict, metrics: dict, timings: dict, manifest: dict,
           commit: dict, pipeline_command: str, note: str | None = None) -> str:
    """README.md of validation/SCENE from the run's records and the export manifest."""
    d_p = rj["d_p"]
    mach = cj.get("machine") or {}
    pc = metrics.get("paper_comparison") or {}
    lines = [
        f"# {scene}: shipped reference data",
        "",
        f"The coarse-grained fields, fits, calibration, metrics, DEM records and report figures of the "
        f"`{scene}` scene (`dem_inputs/scenes/{scene}.toml`): L = {rj['L'] / d_p:.4g} d_p, L_y = "
        f"{rj['L_y'] / d_p:.4g} d_p, H_bed = {rj['H_bed'] / d_p:.4g} d_p, d_p = {d_p * 1e3:g} mm, "
        f"V = {rj['V']:g} m/s, Q0 = {rj['Q0']:g}, time step {rj.get('timestep_fraction_tc')} t_c, "
        f"{rj['n_free']} free particles, seed {rj.get('seed')}.",
        "`make reference-report` rebuilds the scene's report and metrics from these files alone (no DEM) "
        f"into `runs/{scene}/report/`; `tests/workflow/test_reference_data.py` re-derives fit.json and "
        "calibration.json from fields.h5 and checks they match.",
        "",
        "## How it was made",
        "",
        f"- Code: commit `{commit.get('dem_commit')}` ({commit.get('dem_commit_subject')}; "
        f"{commit.get('dem_commit_source')})." + _scene_line(commit),
        f"- DEM: `wetshear dem run {scene} --np {cj.get('ranks')}`: {cj.get('steps')} steps of "
        f"{cj.get('atoms')} atoms in {_hms(cj.get('wall_time_s'))} on {cj.get('ranks')} ranks, "
        f"{(cj.get('particle_steps_per_s') or 0) / 1e6:.3g} M particle-steps/s, finished "
        f"{cj.get('finished_utc')}; machine `{mach.get('host')}` ({mach.get('cpus')} cores, load average "
        f"{mach.get('load_avg_1_5_15')} (1, 5, 15 min) at the end); largest relative liquid drift "
        f"{cj.get('liquid_drift_max_rel')}.",
        f"- Pipeline: `{pipeline_command}`. Stage wall times (s, same machine): "
        + ", ".join(f"{k} {v:.3g}" for k, v in timings.items()) + ".",
        f"- Export: `wetshear export runs/{scene} validation/{scene}` at commit `{commit.get('export_head')}`"
        + ("" if commit.get("export_tree_clean") else " (with uncommitted changes in the working tree)")
        + f", {manifest['wall_s']:.3g} s.",
    ]
    if note:
        lines += [f"- Note: {note}"]
    lines += [
        "",
        "## Files",
        "",
        "| file | bytes | what |",
        "|---|---|---|",
    ]
    what = {"fields.h5": "coarse-grained fields (wetshear-cg/1 schema, float32 fields, gzip 9 + shuffle)",
            "fit.json": "erf fits of v_y -> W(z) and the (2.1) fit (SI)",
            "calibration.json": "calibrated C_liq and its set-up (non-dimensional)",
            "metrics.json": "the report's numbers (docs/workflow.md)",
            "run.json": "the DEM's scene values (SI)", "complete.json": "the DEM run summary",
            "export.json": "this export: sizes, checksums, the float32 check"}
    for f in manifest["files"]:
        lines.append(f"| `{f['name']}` | {f['bytes']} | {what.get(f['name'], '')} |")
    sh = manifest["fields"]["shape"]
    lines += [
        "",
        f"Data files {manifest['total_bytes'] / 1e6:.3g} MB in all (limit {manifest['limit_bytes'] / 1e6:g} MB). Fields: "
        f"{', '.join(manifest['fields']['fields'])}; {sh[0]} windows of {manifest['cg']['window']} snapshots on "
        f"{sh[2]} x {sh[1]} cells ({manifest['cg']['points_per_dp_x']:.3g} x {manifest['cg']['points_per_dp_z']:.3g} "
        f"per d_p; kernel: Gaussian, std {manifest['cg']['kernel_width_dp']:g} d_p); float64 original "
        f"{manifest['fields']['bytes_in'] / 1e6:.3g} MB.",
        "",
        "## float32 check",
        "",
        "fit.json and calibration.json here are the run's own (from the float64 fields).  Re-derived from "
        "the float32 fields.h5 with the same settings (workflow/reference/rederive.py):",
        "",
        "| number | from float64 | from float32 | rel. difference | tolerance |",
        "|---|---|---|---|---|",
    ]
    for k, v in manifest["float32_check"].items():
        rd = "n/a" if v["rel_diff"] is None else f"{v['rel_diff']:.2g}"
        lines.append(f"| {k} | {v['reference']:.6g} | {v['rederived']:.6g} | {rd} | {v['tol']:g} |")
    if pc:
        C = pc.get("C", {})
        lines += ["", "## Headline numbers (metrics.json `paper_comparison`)", "",
                  f"(2.1) fit W_top = {pc['W_top']:.3g}, H = {pc['H']:.3g}, alpha = {pc['alpha']:.3g} "
                  f"(paper 4, 8, 0.88); calibrated C* = {C.get('calibrated_paper', float('nan')):.3g} in the paper "
                  f"convention (paper: 3.099); x_c at t* = {pc['t_max']:.3g}: "
                  + "; ".join(f"{k}: DEM {v['x_c_tmax_dem']:.3g}, paper model {v['x_c_tmax_paper_model']:.3g} "
                              f"(paper {v['x_c72_paper_reported']}), calibrated {v['x_c_tmax_calibrated']:.3g}"
                              for k, v in pc["per_height"].items()) + "."]
    return "\n".join(lines) + "\n"
