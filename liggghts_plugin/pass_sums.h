// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the columns of the plugin's per-atom vectors: the per-particle sums of the pair
 * loop that the two-pass rule exchanges between ranks (bridge_life_cycle.h writes them,
 * liquid_exchange.h communicates them; liquidMigrationExchange), and the bridge life-cycle
 * counters of liquidBridgeEvents (dumped as f_liquidBridgeEvents[1], [2]). */
#ifndef WETSHEAR_PASS_SUMS_H
#define WETSHEAR_PASS_SUMS_H

namespace wetshear {

enum PassSum {
  PASS_RELEASED = 0,  // liquid released by the particle's ruptures this step, m^3 (V_b/2 each)
  PASS_NWET = 1,      // number of the particle's bridges that survive the step
  PASS_NFORM = 2,     // number of the particle's formation candidates (dry touching contacts)
  PASS_NSUMS = 3
};

enum EventColumn {
  EVENT_FORMED = 0,     // bridges formed: 1/2 per pair side, 1 per wall bridge
  EVENT_RUPTURED = 1,   // bridges ruptured, counted the same way
  EVENT_COLUMNS = 2
};

}  // namespace wetshear

#endif
