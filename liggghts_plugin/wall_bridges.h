// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: particle-wall bridges of the liquid/migration model (docs/model.md §3.1, §3.2; docs/plugin.md
 * "Wall bridges").  A bridge forms on contact from the particle's film (up to V_max), pulls with
 * Willett's force with r = 2R, ruptures at s_c and returns all its liquid to the particle's
 * film: the wall holds no liquid.  Only the owned particle is involved, so a wall contact needs
 * no communication and changes its particle's state at once (the wall fixes run after the pair
 * loop). */
#ifndef WETSHEAR_WALL_BRIDGES_H
#define WETSHEAR_WALL_BRIDGES_H

#include "contact_interface.h"

namespace wetshear {

struct LiquidParameters;
class LiquidExchange;

class WallBridges {
public:
  WallBridges(const LiquidParameters &p, const LiquidExchange &liquid) : p(p), liquid(liquid) {}
  // refers to its owner's parameters and properties: never copied with the owner
  WallBridges(const WallBridges &) = delete;
  WallBridges &operator=(const WallBridges &) = delete;

  // One evaluation of a particle-wall contact: touching (overlap >= 0) or separated within
  // LIGGGHTS' range; en is the unit vector from the wall to the particle; the bridge volume is
  // the history value at history_offset.  Films, shares and events change only in the step's
  // real force pass (computeflag and shearupdate set).  (At most 6 arguments with this: a 7th
  // goes on the stack and costs the inlined pair loop a register, cachegrind.)
  void contact(LIGGGHTS::ContactModels::SurfacesCloseData &scdata, bool touching, const double en[3],
               LIGGGHTS::ContactModels::ForceData &i_forces, int history_offset) const;

private:
  const LiquidParameters &p;
  const LiquidExchange &liquid;
};

}  // namespace wetshear

#endif
