# SPDX-License-Identifier: GPL-2.0-or-later
"""The typed run-file records (workflow/records): every shipped and every real run file reads
back to exactly its content, bad files get one line naming the file and the field, and no
module outside workflow/records parses a run file by hand."""
import json
import re
import subprocess

import pytest

from workflow.errors import UserError
from workflow.layout import ROOT
from workflow.records import (BY_FILE, CalibrationRecord, CompletionRecord, EnsembleRecord, FitRecord,
                              MetricsRecord, RunRecord)

SHIPPED = ROOT / "validation" / "paper72"


@pytest.mark.parametrize("name", ["run.json", "complete.json", "fit.json", "calibration.json", "metrics.json"])
def test_a_shipped_run_file_reads_back_to_its_content(name):
    path = SHIPPED / name
    record = BY_FILE[name].from_json(path)
    assert record.to_json() == json.loads(path.read_text())
    assert list(record.to_json()) == list(json.loads(path.read_text()))        # and in the writer's order


def test_the_records_of_a_real_run_hold_what_its_writer_wrote(tiny_run):
    """tiny's run.json and complete.json (written through their records by `wetshear dem run`)."""
    for name, path in (("run.json", tiny_run / "dem" / "run.json"), ("complete.json", tiny_run / "dem" / "complete.json")):
        rec = BY_FILE[name].from_json(path)
        assert rec.to_json() == json.loads(path.read_text()) and rec.absent <= set(rec.WRITTEN_WHEN_SET)
    rj = RunRecord.from_json(tiny_run / "dem" / "run.json")
    assert rj.shear_s == pytest.approx(rj.dump_times_since_shear_start[-1]) and rj.liquid_mode == "full"


def test_older_files_read_with_their_new_fields_absent_and_write_without_them():
    cal = CalibrationRecord.from_json(SHIPPED / "calibration.json")     # made before the migration fields
    assert "migration" in cal.absent and cal.migration == {} and "migration" not in cal.to_json()
    assert cal.convention == "paper" and isinstance(cal.fit.C, float) and cal.setup.nx == 120
    fit = FitRecord.from_json(SHIPPED / "fit.json")
    assert fit.ok and fit.band_fit_note is None and fit.origin == 0.0


def _write(tmp_path, name, data):
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


@pytest.mark.parametrize("record, name, change, message", [
    (RunRecord, "run.json", {"d_p": [0.002]}, "field 'd_p' must be a number or null, got [0.002]"),
    (RunRecord, "run.json", {"d_p": -0.002}, "field 'd_p' must be > 0"),
    (RunRecord, "run.json", {"V": "fast"}, "field 'V' must be a number or null, got 'fast'"),
    (RunRecord, "run.json", {"dt": True}, "field 'dt' must be a number or null, got True"),
    (RunRecord, "run.json", {"bridges_columns": [1, 2]}, "field 'bridges_columns' must be a list of column names"),
    (RunRecord, "run.json", {"shear_start_step": 2.5}, "field 'shear_start_step' must be an integer or null"),
    (CompletionRecord, "complete.json", {"atoms": "many"}, "field 'atoms' must be an integer"),
    (FitRecord, "fit.json", {"W": 3.0}, "field 'W' must be a list or null, got 3.0"),
    (CalibrationRecord, "calibration.json", {"C_liq": 0.0}, "field 'C_liq' must be > 0"),
    (CalibrationRecord, "calibration.json", {"fit": {"C": 0.1}}, "field 'fit': missing field 'C_err'"),
    (CalibrationRecord, "calibration.json", {"setup": [1, 2]}, "field 'setup' must be SetupRecord"),
    (MetricsRecord, "metrics.json", {"study": {}}, "field 'study' must be a list"),
])
def test_a_bad_field_is_refused_naming_the_file_and_the_field(tmp_path, record, name, change, message):
    data = {**json.loads((SHIPPED / name).read_text()), **change}
    path = _write(tmp_path, name, data)
    with pytest.raises(UserError) as exc:
        record.from_json(path)
    assert str(exc.value).startswith(str(path)) and message in str(exc.value)


@pytest.mark.parametrize("name, field", [("complete.json", "wall_time_s"), ("calibration.json", "setup"),
                                         ("metrics.json", "C_liq")])
def test_a_missing_required_field_is_refused(tmp_path, name, field):
    data = json.loads((SHIPPED / name).read_text())
    del data[field]
    path = _write(tmp_path, name, data)
    with pytest.raises(UserError, match=f"{re.escape(str(path))}: missing field '{field}'"):
        BY_FILE[name].from_json(path)


def test_a_reader_requires_the_fields_it_needs(tmp_path):
    """run.json's fields are all optional in the file (the cg stage needs only dt); a reader that
    needs one gets one line naming the file and the field, absent or null."""
    path = _write(tmp_path, "run.json", {"dt": 1e-5, "H_bed": None})
    rj = RunRecord.from_json(path)
    assert rj.require("dt") == 1e-5
    with pytest.raises(UserError, match=f"{re.escape(str(path))}: missing field 'd_p'"):
        rj.require("dt", "d_p")
    with pytest.raises(UserError, match="field 'H_bed' must be a number, got None"):
        rj.require("H_bed")


def test_not_json_or_not_an_object_or_missing(tmp_path):
    for text, message in (("{half", "not valid JSON"), ("[1, 2]", "expected a JSON object")):
        p = tmp_path / "run.json"
        p.write_text(text)
        with pytest.raises(UserError, match=message):
            RunRecord.from_json(p)
    with pytest.raises(UserError, match="missing .*wetshear dem run"):
        RunRecord.from_json(tmp_path / "absent.json")


def test_an_ensemble_reads_its_spreads_as_records(tmp_path):
    from workflow.analysis.ensemble import aggregate
    content = aggregate({"a-s1": {"estimators": {"field": {"C_liq": 0.04, "C_liq_err": 0.01}}},
                         "a-s2": {"estimators": {"field": {"C_liq": 0.06, "C_liq_err": 0.01}}}})
    path = tmp_path / "ensemble.json"
    path.write_text(json.dumps(content))
    ens = EnsembleRecord.from_json(path)
    assert ens.estimators["field"].mean == pytest.approx(0.05) and ens.estimators["field"].n == 2
    assert ens.to_json() == json.loads(path.read_text())
    bad = {**content, "estimators": {"field": {"mean": 0.05}}}
    path.write_text(json.dumps(bad))
    with pytest.raises(UserError, match=r"field 'estimators'\['field'\]: missing field 'runs'"):
        EnsembleRecord.from_json(path)


#: a run file's path or name next to a hand parse (json.load(s) or the generic read_json)
_LAYOUT = r"(run_json|dem_complete|fit_file|calibration_file|metrics_file|ensemble_file)\("
_NAMES = r"(run|complete|fit|calibration|ensemble|metrics)\.json"


def test_no_module_outside_the_records_parses_a_run_file_by_hand():
    files = subprocess.run(["git", "ls-files", "workflow/*.py"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    offenders = []
    for f in files:
        if f.startswith("workflow/records/"):
            continue
        for k, line in enumerate((ROOT / f).read_text().splitlines(), 1):
            if re.search(r"json\.loads?\(|read_json\(", line) and (re.search(_LAYOUT, line) or
                                                                   re.search(_NAMES, line)):
                offenders.append(f"{f}:{k}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
