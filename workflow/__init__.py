# SPDX-License-Identifier: GPL-2.0-or-later
"""wetshear workflow: scenes, DEM runner, calibration, report, study and the `wetshear` CLI.

Only this package knows the on-disk layout of a run (see workflow.layout).
"""
