# SPDX-License-Identifier: GPL-2.0-or-later
"""The report's C_liq section on the shipped paper-width calibration and a synthetic ensemble."""
import json
from pathlib import Path

from workflow.analysis.ensemble import load_ensemble
from workflow.report.cliq_section import cliq_section

ROOT = Path(__file__).resolve().parents[2]


def test_section_on_the_shipped_calibration(tmp_path):
    cal = json.loads((ROOT / "validation" / "paper72" / "calibration.json").read_text())
    ens = {"estimators": {"field": {"mean": 0.05, "sem": 0.005, "std": 0.01, "min": 0.04, "max": 0.06, "n": 4}}}
    sec = cliq_section(cal, tmp_path, ens)
    assert [p.name for p, _ in sec.figs] == ["cliq_estimators.png", "cliq_xc_vs_C.png"]
    assert all(p.stat().st_size > 5000 for p, _ in sec.figs)
    assert "<h2>C_liq</h2>" in sec.html and "over 4 seeds" in sec.html
    assert set(sec.metrics) >= {"field", "drain", "xc", "micro", "ensemble"}
    assert sec.metrics["field"] == cal["estimators"]["field"]["C_liq"]


def test_load_ensemble_drops_the_seed_suffix(tmp_path):
    (tmp_path / "tiny-ensemble").mkdir()
    (tmp_path / "tiny-ensemble" / "ensemble.json").write_text('{"estimators": {}}')
    assert load_ensemble(tmp_path, "tiny-s3") == {"estimators": {}}
    assert load_ensemble(tmp_path, "demo") is None


def test_xc_at_t72_grows_like_ln_C(tmp_path):
    """Once the peak has left the band centre (C t >> 1: the drift regime, C* from 0.3 to 10 over
    the synthetic run's 2 s), x_c is linear in ln C: equal steps per half decade of C (to 20 %),
    about 1.1-1.5 d_p per decade as the section says of the paper's run (0.8-2 asserted)."""
    import sys

    import numpy as np

    sys.path.insert(0, str(Path(__file__).parent))
    from wf_synthetic import make_run

    from workflow.analysis.inputs import load
    from workflow.report.cliq_section import xc_vs_C_t72

    dem = load(make_run(tmp_path / "syn"))
    Cs = np.geomspace(0.3, 10.0, 7)                       # half-decade steps
    c = xc_vs_C_t72(dem, t_shear_s=2.0, Cs=Cs)
    keys = [k for k in c if k.startswith("z=")]
    assert len(keys) == 2
    for key in keys:
        xc = np.asarray(c[key])
        assert np.all(np.isfinite(xc)), (key, xc)
        steps = np.diff(xc)                               # per half decade of C
        assert np.all(steps > 0), (key, xc)               # x_c moves out as C grows
        assert np.ptp(steps) <= 0.2 * steps.mean(), (key, steps)      # ... by equal steps in ln C
        per_decade = (xc[-1] - xc[0]) / np.log10(Cs[-1] / Cs[0])
        assert 0.8 <= per_decade <= 2.0, (key, per_decade)
    sec = cliq_section(json.loads((ROOT / "validation" / "paper72" / "calibration.json").read_text()),
                       tmp_path, None, dem=dem)
    assert "x_c_t72_vs_C" in sec.metrics


def test_estimator_at_or_below_zero_is_drawn_as_unresolved(tmp_path):
    """Friction 0.01 on the demo cell gave micro C* = -1.1e-4 (migration into the band): the
    report used to end in matplotlib's negative-yerr traceback."""
    from workflow.report.cliq_section import fig_estimates

    cal = {"estimators": {"field": {"C_liq": 1e-4, "C_liq_err": 1e-5}, "drain": {"C_liq": 1e-4, "C_liq_err": None},
                          "xc": {"C_liq": 0.2, "C_liq_err": 0.1}, "micro": {"C_liq": -1.1e-4, "C_liq_err": 3e-5}}}
    ens = {"estimators": {"micro": {"mean": -1e-4, "std": 1e-4, "n": 2}, "field": {"mean": 1e-4, "std": float("nan"), "n": 1}}}
    out = fig_estimates(cal, ens, tmp_path / "est.png")
    assert out.stat().st_size > 1000
