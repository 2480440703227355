# SPDX-License-Identifier: GPL-2.0-or-later
"""The DEM side: scenes, LIGGGHTS input decks, the mpirun runner."""
