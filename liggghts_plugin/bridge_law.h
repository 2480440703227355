// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the bridge law of the liquid/migration model (docs/model.md §3.2): Willett's capillary
 * force and Lian's rupture distance as pure inline functions of the geometry (r, s), the bridge
 * volume V_b and the liquid (gamma, theta).  No LIGGGHTS types and no state: the same law for
 * particle-particle and particle-wall bridges.  Units SI (m, m^3, N, N/m, radians). */
#ifndef WETSHEAR_BRIDGE_LAW_H
#define WETSHEAR_BRIDGE_LAW_H

#include <cmath>

namespace wetshear {
namespace bridge_law {

// Willett et al. (2000), simplified (docs/model.md §3.2): the coefficients of s^ and s^^2 in the
// denominator of F(s) = F0 / (1 + 1.05 s^ + 2.5 s^^2)
constexpr double WILLETT_LINEAR = 1.05;
constexpr double WILLETT_QUADRATIC = 2.5;

// contact angle of a pair (radians): theta_ij = (theta_i + theta_j) / 2
inline double pair_angle(double theta_i, double theta_j) { return 0.5 * (theta_i + theta_j); }

// effective radius of a particle pair (m): r = 2 R1 R2 / (R1 + R2)
inline double effective_radius(double R1, double R2) { return 2. * R1 * R2 / (R1 + R2); }

// effective radius of a particle at a wall (m): r = 2 R (a pair with R2 -> infinity)
inline double wall_effective_radius(double R) { return 2. * R; }

// force per unit effective radius of a touching bridge (N/m): 2 pi gamma cos(theta)
inline double force_per_radius(double gamma, double theta) { return 2. * M_PI * gamma * std::cos(theta); }

// force of a touching bridge (N): F0 = r * 2 pi gamma cos(theta), from force_per_radius
inline double contact_force(double reff, double force_per_r) { return reff * force_per_r; }

// Willett's force at separation s (m) of a bridge of volume Vb > 0 (m^3), attractive (N):
// F0 when touching (s <= 0), else F0 / (1 + 1.05 s^ + 2.5 s^^2), s^ = s sqrt(r / V_b)
inline double willett_force(double F0, double s, double reff, double Vb)
{
  if (s <= 0.) return F0;
  const double sh = s * std::sqrt(reff / Vb);
  return F0 / (1. + WILLETT_LINEAR * sh + WILLETT_QUADRATIC * sh * sh);
}

// Lian et al. (1993): rupture distance s_c = (1 + theta/2) V_b^(1/3), no radius in it
// (docs/model.md §3.2; unequal radii enter only through r and s); the factor 1 + theta/2
// depends on the atom types only and is tabulated per type pair (liquid_parameters.h)
inline double rupture_factor(double theta) { return 1. + 0.5 * theta; }
inline double rupture_distance(double rupture_fac, double Vb) { return rupture_fac * std::cbrt(Vb); }

}  // namespace bridge_law
}  // namespace wetshear

#endif
