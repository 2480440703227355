// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: cohesion model "liquid/migration" for LIGGGHTS 3.8 (built out of tree).
 *
 * Physics: docs/model.md §3 (docs/plugin.md is the user reference and lists which file
 * holds which rule).  This class only wires the units into LIGGGHTS' contact-model hooks:
 *   liquid_parameters.h    the parameters (fix property/global, two on/off keywords), per-type-pair
 *                          tables, type check
 *   bridge_law.h           Willett's force and Lian's rupture distance (3.2), pure functions
 *   bridge_force.h         the bridge force into LIGGGHTS' force accumulators
 *   bridge_life_cycle.h    pair bridges: formation on contact (3.1), rupture and redistribution
 *                          (3.3) in the two-pass form that is independent of the decomposition
 *   wall_bridges.h         particle-wall bridges
 *   liquid_exchange.h      per-particle properties, ghost communication, lost-liquid bookkeeping
 *   rupture_range.h        the contact_distance_factor that keeps wet pairs evaluated to rupture
 *   dry_pair_compaction.h  trimming of the dry far pairs from the pair list at each build
 * Per contact: one history value, the bridge volume V_b (m^3), first value of the model.
 * Per particle: fix property/atom liquidFilmVolume, liquidBridgeShare, liquidLost (+ internal).
 */
#ifndef WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_H
#define WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_H

#include "contact_models.h"
#include "cohesion_model_base.h"
#include "bridge_life_cycle.h"
#include "dry_pair_compaction.h"
#include "liquid_exchange.h"
#include "liquid_parameters.h"
#include "wall_bridges.h"

namespace LIGGGHTS {
namespace ContactModels {

// cohesion model id (6 bits; LIGGGHTS uses 1, 2, 7, 8)
static const int COHESION_LIQUID_MIGRATION = 21;

template<>
class CohesionModel<COHESION_LIQUID_MIGRATION> : public CohesionModelBase {
public:
  CohesionModel(LAMMPS *lmp, IContactHistorySetup *hsetup, ContactModelBase *cmb);

  void registerSettings(Settings &settings);
  void postSettings(IContactHistorySetup *hsetup, ContactModelBase *cmb);
  void connectToProperties(PropertyRegistry &registry);
  void beginPass(SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces);
  void endPass(SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces);
  void surfacesIntersect(SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces);
  void endSurfacesIntersect(SurfacesIntersectData &, ForceData &, ForceData &) {}
  void surfacesClose(SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces);

private:
  // surfacesClose of a pair with a bridge (V_b > 0); out of line: surfacesClose itself is
  // inlined into the pair loop, where nearly all its calls are dry pairs that return at once
  void wetSurfacesClose(SurfacesCloseData &scdata, double Vb, ForceData &i_forces, ForceData &j_forces);

  int history_offset;
  bool is_wall_model;                   // instance of a fix wall/gran (else of the pair style)
  wetshear::LiquidParameters params;    // keywords at pair_style, the rest at every init
  wetshear::LiquidExchange liquid;      // per-particle state and its communication
  wetshear::PairBridgeLifeCycle pairs;  // pass state of the pair loop (pair instance only)
  wetshear::WallBridges walls;          // wall instance only
  wetshear::DryPairTrimmer trimmer;     // pair instance only
};

}  // namespace ContactModels
}  // namespace LIGGGHTS

#include "cohesion_model_liquid_migration_inline.h"

#endif
