"""Shipped reference data of a finished run (validation/SCENE/): export, re-derivation, rebuild."""
