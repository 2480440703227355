// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the cut-off of the liquid/migration model (docs/plugin.md "Cut-off"): LIGGGHTS must
 * evaluate every wet pair up to its rupture distance, so the model registers a
 * contact_distance_factor covering the largest rupture distance s_c(V_max, theta_max) (docs/model.md §3.2)
 * at the smallest radius, and refuses a primitive wall whose neighbour skin is too short. */
#ifndef WETSHEAR_RUPTURE_RANGE_H
#define WETSHEAR_RUPTURE_RANGE_H

namespace LAMMPS_NS { class LAMMPS; }
class PropertyRegistry;  // LIGGGHTS (global namespace)

namespace wetshear {

struct LiquidParameters;

// LIGGGHTS' evaluation range reaches 10 % beyond s_c(V_max): a stretched bridge that moves past
// its s_c during one step is still evaluated at the next and ruptures there instead of leaving
// the range unruptured (lost liquid); a wet pair should move less than 0.1 s_c per step.
constexpr double RUPTURE_RANGE_MARGIN = 1.1;

// At every init (collective: MPI_Allreduce of the smallest radius): registers
// contact_distance_factor >= 1 + 1.1 s_c(V_max) / (2 r_min) for pairs (/ r_min with
// is_wall), checks the skin of primitive walls that use the model (is_wall) and prints the
// values.  error->all if no radius is known or a primitive wall's skin is too short.
void register_rupture_range(LAMMPS_NS::LAMMPS *lmp, ::PropertyRegistry &registry,
                            const LiquidParameters &p, bool is_wall);

}  // namespace wetshear

#endif
