# SPDX-License-Identifier: GPL-2.0-or-later
"""On-disk layout of one wetshear run (the only place that knows it).

runs/SCENE/
  dem/            LIGGGHTS input (in.liggghts), log, thermo, restarts/, complete.json
  dem/dumps/      atoms.<step>.txt (dump custom), bridges.<step>.txt (dump local); burst/: the
                  dense dumps after the shear
  dem/run.json    scene values in SI needed downstream (d_p, V, L, L_y, H, Q0, dt, ...)
  cg/fields.h5    coarse-grained fields (+ fields.xdmf, + the wet-contact numbers N_c(z));
                  cg/fit.json: W(z) fit
  calibrate/      calibration.json
  continuum/      calibrated.h5 (calibrated continuum runs), study.json, variants.json
  forecast/       forecast_T<T>[_<estimator>][_from-<RUN>].json (wetshear forecast), forecast.json
                  (the forecast trade: wetshear forecast-trade)
  timings/        STAGE.json: wall time of each pipeline stage
  report/         index.html, metrics.json, *.png

Every other module asks these functions for a path; none builds one itself.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from workflow.errors import UserError

ROOT = Path(__file__).resolve().parent.parent

#: a scene or run name: one path component of these characters, not starting with '.'
NAME_PATTERN = re.compile(r"[A-Za-z0-9_.-]+")
#: longest name: a run folder's files add suffixes (NAME-ensemble, forecast_T*_from-NAME.json) to
#: it within the 255 bytes a file name may have
NAME_MAX = 100


def runs_root() -> Path:
    """Root of all runs: $WETSHEAR_RUNS or <repo>/runs (an empty WETSHEAR_RUNS counts as unset,
    as in the Makefile's $(or $(WETSHEAR_RUNS),runs): never the current directory)."""
    return Path(os.environ.get("WETSHEAR_RUNS") or ROOT / "runs")


def check_name(name, what: str = "scene name") -> str:
    """``name`` if it is a safe run name (NAME_PATTERN, not starting with '.'), else UserError.

    A scene's name becomes its run folder (and a path of the shipped reference data): a name
    such as "../x" or "a/b" would put a run, and a --force deletion, outside the runs root."""
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name) or name.startswith("."):
        raise UserError(f"{what} {name!r}: must be one path component of letters, digits, '_', '.', '-' "
                        "and not start with '.'")
    if len(name) > NAME_MAX:
        raise UserError(f"{what} {name[:20]}...: {len(name)} characters, more than {NAME_MAX} (its run folder and "
                        "files must fit the file system's name limit)")
    return name


def short(path, keep: int = 160) -> str:
    """``path`` as a message shows it: at most ``keep`` characters (a 4,000-character path would
    fill the one line of the error)."""
    text = str(path)
    return text if len(text) <= keep else f"{text[:keep // 2]}...{text[-(keep // 2):]} ({len(text)} characters)"


def resolved(path, what: str = "path") -> Path:
    """``path`` with its symbolic links followed (Path.resolve); a symbolic-link loop is a
    UserError naming it, not a RuntimeError."""
    try:
        return Path(path).resolve()
    except RuntimeError:             # Python 3.11: "Symlink loop from ..."
        raise UserError(f"{short(path)}: a loop of symbolic links ({what}); replace the link by a folder") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"{short(path)}: cannot be resolved ({what}: {getattr(exc, 'strerror', None) or exc})") from None


def check_inside(path: Path, root: Path | None = None) -> Path:
    """``path`` if it resolves (symlinks followed) to a folder strictly inside ``root`` (default:
    the runs root); UserError otherwise.  Checked before anything is written or deleted."""
    root = runs_root() if root is None else Path(root)
    real, base = resolved(path, "a run folder"), resolved(root, "the runs root")
    if real == base or base not in real.parents:
        raise UserError(f"{short(path)}: resolves to {short(real)}, outside the runs root {short(base)}; "
                        "refusing to write there")
    return Path(path)


def _work_tree(path: Path) -> Path | None:
    """The nearest folder at or above ``path`` (resolved) that is a git work tree (holds .git)."""
    for p in (path, *path.parents):
        try:
            if (p / ".git").exists():
                return p
        except OSError:              # a name too long to test: not a work tree we can see
            continue
    return None


def check_not_in_sources(path: Path, what: str = "the runs root") -> Path:
    """``path`` (a runs root or a run folder) if runs may be written there: not inside this
    checkout or any other git work tree, unless inside the checkout's own runs/ (the default runs
    root and the sweeps' runs roots in it).  A run folder among sources would mix its outputs with
    them, and `dem run --force` (docs/workflow.md, "One process per run folder") would clear them."""
    real = resolved(path, what)
    own = resolved(ROOT / "runs", "the checkout's runs/")
    if real == own or own in real.parents:
        return Path(path)
    tree = ROOT.resolve() if (real == ROOT.resolve() or ROOT.resolve() in real.parents) else _work_tree(real)
    if tree is not None:
        raise UserError(f"{short(path)}: {what} lies inside the git work tree {short(tree)} (source files); "
                        f"runs are written only outside a checkout or in {own}: set WETSHEAR_RUNS to such a folder")
    return Path(path)


def seed_run_name(scene: str, seed: int) -> str:
    """The run name of a scene's seed run, SCENE-sN (`wetshear dem run SCENE --seed N`)."""
    return f"{scene}-s{int(seed)}"


def base_scene(name: str) -> str:
    """The scene a run name belongs to: a seed run's SCENE-sN suffix dropped."""
    return re.sub(r"-s\d+$", "", name or "")


def ensemble_file(scene: str, root: Path | None = None) -> Path:
    """ROOT/BASE-ensemble/ensemble.json of a scene's seed runs (`wetshear ensemble`; BASE: the
    scene with a seed run's -sN dropped), ROOT the runs root by default.  BASE may be the name of
    any run folder that stays one path component with its suffix (a run given by its path,
    `wetshear report 'DIR/<a name>'`, looks its ensemble up and finds none); the writer,
    `wetshear ensemble SCENE`, checks SCENE as a scene name (check_name) first."""
    base = base_scene(scene)
    if (not base or "/" in base or "\0" in base or base in (".", "..")
            or len(f"{base}-ensemble".encode()) > 255):
        check_name(base)             # UserError with the reason
    return Path(runs_root() if root is None else root) / f"{base}-ensemble" / "ensemble.json"


def run_dir(scene: str) -> Path:
    """runs_root()/SCENE for a safe name (check_name) that resolves inside the runs root, which
    lies outside any git work tree but the checkout's runs/ (check_not_in_sources)."""
    root = runs_root()
    check_not_in_sources(root)
    return check_not_in_sources(check_inside(root / check_name(scene)), "the run folder")


def dem_dir(run: Path) -> Path:
    return Path(run) / "dem"


def dumps_dir(run: Path) -> Path:
    return dem_dir(run) / "dumps"


def burst_dumps_dir(run: Path) -> Path:
    """Dense dumps of the burst stage after the shear (same file names as dumps/)."""
    return dumps_dir(run) / "burst"


def atoms_glob(run: Path) -> str:
    return str(dumps_dir(run) / "atoms.*.txt")


def bridges_glob(run: Path) -> str:
    return str(dumps_dir(run) / "bridges.*.txt")


def run_json(run: Path) -> Path:
    return dem_dir(run) / "run.json"


def dem_complete(run: Path) -> Path:
    return dem_dir(run) / "complete.json"


def cg_dir(run: Path) -> Path:
    return Path(run) / "cg"


def cg_file(run: Path) -> Path:
    return cg_dir(run) / "fields.h5"


def fit_file(run: Path) -> Path:
    return cg_dir(run) / "fit.json"


def calibration_file(run: Path) -> Path:
    return Path(run) / "calibrate" / "calibration.json"


def continuum_dir(run: Path) -> Path:
    return Path(run) / "continuum"


def calibrated_file(run: Path) -> Path:
    """The calibrated continuum runs (full, simplified, drift, diffusion)."""
    return continuum_dir(run) / "calibrated.h5"


def study_file(run: Path) -> Path:
    """The speed-accuracy study of every modelling tier."""
    return continuum_dir(run) / "study.json"


def variants_file(run: Path) -> Path:
    """The beyond-the-paper variants (C_liq(depth), gravity flux)."""
    return continuum_dir(run) / "variants.json"


def laws_dir(run: Path) -> Path:
    """Which transport law the run requires (workflow.analysis.law_trial)."""
    return Path(run) / "laws"


def laws_file(run: Path) -> Path:
    """laws/laws.json: the law trial's record."""
    return laws_dir(run) / "laws.json"


def forecast_dir(run: Path) -> Path:
    """Forecasts of the run's long-time DEM from a short calibration (workflow.analysis.forecast)."""
    return Path(run) / "forecast"


def forecast_file(run: Path, T_s: float, estimator: str = "field", calibrated_on: str | None = None,
                  law: str = "paper") -> Path:
    """forecast/forecast_T<T>.json of a forecast calibrated on the run's own first T s with the
    field estimator and the paper's law; _<estimator>, _law-<LAW> and _from-<RUN> name the other choices."""
    name = f"forecast_T{T_s:g}" + ("" if estimator == "field" else f"_{estimator}")
    if law != "paper":
        name += f"_law-{check_name(law, 'law name')}"
    if calibrated_on is not None and calibrated_on != Path(run).name:
        name += f"_from-{check_name(calibrated_on, 'run name')}"
    return forecast_dir(run) / f"{name}.json"


def forecast_trade_file(run: Path) -> Path:
    """forecast/forecast.json: the measured trade of DEM length against forecast error
    (workflow.analysis.forecast_trade; shipped as validation/SCENE/forecast.json)."""
    return forecast_dir(run) / "forecast.json"


def timings_dir(run: Path) -> Path:
    """Where the pipeline records each stage's wall time (STAGE.json: {"wall_s": s})."""
    return Path(run) / "timings"


def timing_file(run: Path, stage: str) -> Path:
    return timings_dir(run) / f"{stage}.json"


def report_dir(run: Path) -> Path:
    return Path(run) / "report"


#: the report's two files in its folder (report_dir, or the folder a report is written to)
METRICS_NAME, REPORT_PAGE_NAME = "metrics.json", "index.html"


def metrics_file(run: Path) -> Path:
    """RUN/report/metrics.json: the report's numbers."""
    return report_dir(run) / METRICS_NAME


# ---- one process per stage and run: lock files, the outputs whose stale temporaries a stage
# removes (workflow/locks.py, docs/workflow.md "One process per run folder") ------------------

def calibrate_dir(run: Path) -> Path:
    return calibration_file(run).parent


#: stage -> the folder that holds its lock file and its outputs
STAGE_DIRS = {"dem": dem_dir, "cg": cg_dir, "fit": cg_dir, "calibrate": calibrate_dir,
              "continuum": continuum_dir, "study": continuum_dir, "variants": continuum_dir,
              "report": report_dir, "forecast": forecast_dir, "laws": laws_dir}


def lock_file(run: Path, stage: str) -> Path:
    """The lock file of ``stage`` in ``run`` (dem: dem/.dem.lock); it holds the PID of the holder."""
    return STAGE_DIRS[stage](run) / f".{stage}.lock"


def stage_temp_targets(run: Path, stage: str) -> tuple[list[Path], list[Path]]:
    """(files, folders): the stage's atomically written outputs, whose stale temporaries
    (workflow.atomic.temp_glob) the next run of the stage removes, and the folders of which it
    removes every temporary (the DEM runner's and the report's own folders)."""
    files = {"cg": [cg_file(run), cg_file(run).with_suffix(".xdmf")], "fit": [fit_file(run)],
             "calibrate": [calibration_file(run)], "continuum": [calibrated_file(run)],
             "study": [study_file(run)], "variants": [variants_file(run)], "laws": [laws_file(run)]}.get(stage, [])
    folders = {"dem": [dem_dir(run), chunks_dir(run), thermo_dir(run)],
               "report": [report_dir(run)]}.get(stage, [])
    if stage == "dem":   # the runner's folders only once its state proves dem/ a run's (workflow/dem/runner.py)
        files = [state_file(run)]
        folders = folders if state_file(run).is_file() and not state_file(run).is_symlink() else []
    return files, folders


def _checkout(sub: str) -> Path:
    """ROOT/sub, the scenes and templates the commands read at run time: they ship with the
    checkout, not with the Python packages (a wheel holds the code only)."""
    p = ROOT / sub
    if not p.is_dir():
        raise UserError(f"{p}: not found; wetshear's scenes and LIGGGHTS templates come with its checkout "
                        "(git clone, then `make setup`), not with an installed wheel")
    return p


def scenes_dir() -> Path:
    return _checkout("dem_inputs/scenes")


def templates_dir() -> Path:
    return _checkout("dem_inputs/templates")


def plugin_library() -> Path:
    """The liquid/migration plugin shared library built by `make plugin`."""
    return Path(os.environ.get("WETSHEAR_PLUGIN", ROOT / "liggghts_plugin" / "build" / "libliquidmigration.so"))


# ---- inside dem/: the paths only the DEM runner uses ------------------------------------

def chunks_dir(run: Path) -> Path:
    """Rendered LIGGGHTS input of each chunk: chunk.NNN.liggghts."""
    return dem_dir(run) / "chunks"


def chunk_input(run: Path, index: int) -> Path:
    return chunks_dir(run) / f"chunk.{index:03d}.liggghts"


def logs_dir(run: Path) -> Path:
    return dem_dir(run) / "logs"


def chunk_log(run: Path, index: int) -> Path:
    return logs_dir(run) / f"chunk.{index:03d}.log"


def restarts_dir(run: Path) -> Path:
    return dem_dir(run) / "restarts"


def chunk_restart(run: Path, index: int) -> Path:
    """Restart file written at the end of chunk `index` (the checkpoint)."""
    return restarts_dir(run) / f"chunk.{index:03d}.restart"


def thermo_dir(run: Path) -> Path:
    return dem_dir(run) / "thermo"


def chunk_thermo(run: Path, index: int) -> Path:
    return thermo_dir(run) / f"chunk.{index:03d}.txt"


def thermo_file(run: Path) -> Path:
    """All thermo rows of the run (columns: workflow.dem.deck.THERMO_COLUMNS)."""
    return dem_dir(run) / "thermo.txt"


def state_file(run: Path) -> Path:
    """Runner state: scene digest, chunks done, liquid reference (for --resume)."""
    return dem_dir(run) / "state.json"


def input_copy(run: Path) -> Path:
    """A copy of the LIGGGHTS input of the chunk that ran last (dem/in.liggghts)."""
    return dem_dir(run) / "in.liggghts"


def glued_file(run: Path) -> Path:
    """create_atoms lines of the glued wall particles (included by chunk 0)."""
    return dem_dir(run) / "glued.liggghts"


def settled_file(run: Path) -> Path:
    """Free particles after settling (id type x y z), written by the last settle chunk."""
    return dem_dir(run) / "settled.txt"


# ---- shipped reference data: validation/SCENE/ (workflow/reference, issue 13) -------------

def validation_dir(scene: str) -> Path:
    """The reference data of a scene shipped with the repository (README.md there)."""
    return check_inside(ROOT / "validation" / check_name(scene), ROOT / "validation")


def dem_settings_file() -> Path:
    """The measured DEM speed-accuracy trade shipped with the repository (docs/scenes.md)."""
    return validation_dir("dem_settings") / "dem_settings.json"


def reference_files(run: Path) -> dict[str, Path]:
    """Shipped file name -> the path of the run it is exported from (and laid out at again
    when the report is rebuilt from it).  Besides these: timings/ (the run's timings) and
    figures/ (the report's PNGs)."""
    return {"fields.h5": cg_file(run), "fit.json": fit_file(run), "calibration.json": calibration_file(run),
            "metrics.json": report_dir(run) / "metrics.json", "run.json": run_json(run),
            "complete.json": dem_complete(run)}


def reference_optional_files(run: Path) -> dict[str, Path]:
    """Shipped files a reference directory may hold besides reference_files: the forecast trade
    (`wetshear forecast-trade`, its figure is figures/forecast.png)."""
    return {"forecast.json": forecast_trade_file(run)}
