# SPDX-License-Identifier: GPL-2.0-or-later
"""C_liq without a DEM: a closure of the material fitted over a design of DEM runs
(docs/sensitivity.md, "The closure").  data: the training table from sweep.json files; gp: the
Gaussian-process regression per score with its leave-one-out check; sobol: global sensitivity
indices; record: closure.json, verified before use; scene: a scene's place in the design's box."""
