# SPDX-License-Identifier: GPL-2.0-or-later
"""The JSON record a benchmark writes with ``--json PATH`` (one per benchmark; the README and
docs quote the shipped ones in validation/bench/, validation/bench/README.md).

A record holds what the benchmark printed, as numbers, and where it was measured: the
machine (host, usable cores, the load average when the benchmark started and when it ended),
the code (commit, clean tree), the command line and the UTC times.  These machines are noisy:
the ratios measured in one run are the result, the absolute times are its context."""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from workflow.atomic import write_json  # noqa: E402
from workflow.code_version import code_record  # noqa: E402
from workflow.dem.runner import machine_record, utc_stamp  # noqa: E402

SCHEMA = "wetshear-benchmark/1"


class BenchRecord:
    """Collects the results of one benchmark run; `write` puts them into PATH atomically."""

    def __init__(self, name: str):
        self.name = name
        self.started_utc = utc_stamp()
        self.machine_at_start = machine_record()
        self.results: dict = {}

    def write(self, path: Path | None) -> None:
        if path is None:
            return
        doc = {"schema": SCHEMA, "benchmark": self.name, "command": " ".join(["python", *sys.argv]),
               "started_utc": self.started_utc,
               "finished_utc": utc_stamp(),
               "machine_at_start": self.machine_at_start, "machine_at_end": machine_record(),
               "code": code_record(), "results": self.results}
        write_json(path, doc)
