# SPDX-License-Identifier: GPL-2.0-or-later
"""The analysis of a DEM run: inputs and units, calibration, continuum runs, comparison, study, predict, variants."""
