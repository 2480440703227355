# SPDX-License-Identifier: GPL-2.0-or-later
"""Shipped reference data of a finished run (validation/SCENE/): export, re-derivation, rebuild."""
