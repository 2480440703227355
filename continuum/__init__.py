# SPDX-License-Identifier: GPL-2.0-or-later
"""wetshear continuum: profiles, finite-volume solvers, analytical drift/diffusion, features.

Non-dimensional units (docs/model.md §2): lengths in d_p, time in 1/gdot_c^s.
Main entry points: continuum.solvers.solve_full / solve_simplified (-> ContinuumResult),
continuum.features.peak_location / accumulated_liquid / peak_velocity,
continuum.analytic.drift_solution / diffusion_solution / drift_peak_estimate / peclet.
"""
