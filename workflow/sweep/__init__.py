# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear sweep`: one-at-a-time sensitivity of the DEM results to the scene parameters."""
