# SPDX-License-Identifier: GPL-2.0-or-later
"""One typed record per run file, shared by the file's writer and all its readers.

========================  ==========================  ===========================================
file                      record                      written by
========================  ==========================  ===========================================
dem/run.json              run.RunRecord               workflow.dem.runner.run_record
dem/complete.json         complete.CompletionRecord   workflow.dem.runner.completion_record
cg/fit.json               fit.FitRecord               `wetshear fit` (workflow.cli.fit)
calibrate/calibration.json calibration.CalibrationRecord  workflow.analysis.calibrate.calibrate
SCENE-ensemble/ensemble.json ensemble.EnsembleRecord  `wetshear ensemble` (workflow.cli.ensemble)
report/metrics.json       metrics.MetricsRecord       workflow.report.build
========================  ==========================  ===========================================

``Record.from_json(path)`` reads a file with one-line errors naming the file and the field;
``record.to_json()`` is the content its writer writes (workflow.atomic.write_json).  The paths
come from workflow.layout.
"""
from workflow.records.base import Record, read_json
from workflow.records.calibration import CalibrationRecord, FitResult, SetupRecord
from workflow.records.complete import CompletionRecord
from workflow.records.ensemble import EnsembleRecord, EstimatorSpread
from workflow.records.fit import FitRecord
from workflow.records.metrics import MetricsRecord
from workflow.records.run import RunRecord

#: file name -> its record (the reference export reads each shipped run file through its own)
BY_FILE = {"run.json": RunRecord, "complete.json": CompletionRecord, "fit.json": FitRecord,
           "calibration.json": CalibrationRecord, "ensemble.json": EnsembleRecord, "metrics.json": MetricsRecord}

__all__ = ["BY_FILE", "Record", "read_json", "RunRecord", "CompletionRecord", "FitRecord", "FitResult", "SetupRecord",
           "CalibrationRecord", "EnsembleRecord", "EstimatorSpread", "MetricsRecord"]
