// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: adds a bridge's attractive force (bridge_law.h) to LIGGGHTS' per-contact force
 * accumulators.  The force acts along the centre line only (docs/model.md §3.2): no torque, no
 * viscous term, and it is not added to the normal force used by the friction limit. */
#ifndef WETSHEAR_BRIDGE_FORCE_H
#define WETSHEAR_BRIDGE_FORCE_H

#include "contact_interface.h"

namespace wetshear {

// particle pair: F (N, > 0 attractive) pulls i towards j and j towards i; en is the unit
// vector from j to i
inline void apply_pair_force(double F, const double en[3], LIGGGHTS::ContactModels::ForceData &i_forces,
                             LIGGGHTS::ContactModels::ForceData &j_forces)
{
  const double fx = -F * en[0], fy = -F * en[1], fz = -F * en[2];
  i_forces.delta_F[0] += fx;
  i_forces.delta_F[1] += fy;
  i_forces.delta_F[2] += fz;
  j_forces.delta_F[0] -= fx;
  j_forces.delta_F[1] -= fy;
  j_forces.delta_F[2] -= fz;
}

// particle at a wall: the force on the particle only, scaled by LIGGGHTS' area_ratio of the
// wall contact; en is the unit vector from the wall to the particle
inline void apply_wall_force(double F, const double en[3], double area_ratio,
                             LIGGGHTS::ContactModels::ForceData &i_forces)
{
  const double fx = -F * en[0], fy = -F * en[1], fz = -F * en[2];
  i_forces.delta_F[0] += fx * area_ratio;
  i_forces.delta_F[1] += fy * area_ratio;
  i_forces.delta_F[2] += fz * area_ratio;
}

}  // namespace wetshear

#endif
