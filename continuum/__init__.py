"""wetshear continuum: profiles, finite-volume solvers, analytical drift/diffusion, features."""
