// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the per-particle sums of the pair loop that the two-pass rule exchanges between
 * ranks (bridge_life_cycle.h writes them, liquid_exchange.h communicates them): the columns
 * of the per-atom vector liquidMigrationExchange. */
#ifndef WETSHEAR_PASS_SUMS_H
#define WETSHEAR_PASS_SUMS_H

namespace wetshear {

enum PassSum {
  PASS_RELEASED = 0,  // liquid released by the particle's ruptures this step, m^3 (V_b/2 each)
  PASS_NWET = 1,      // number of the particle's bridges that survive the step
  PASS_NFORM = 2,     // number of the particle's formation candidates (dry touching contacts)
  PASS_NSUMS = 3
};

}  // namespace wetshear

#endif
