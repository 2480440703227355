# SPDX-License-Identifier: GPL-2.0-or-later
"""wetshear coarse graining: LIGGGHTS dumps -> continuum fields (HDF5) and W(z) fits."""
