"""wetshear coarse graining: LIGGGHTS dumps -> continuum fields (HDF5) and W(z) fits."""
