// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: inline hot-path members of the liquid/migration cohesion model (pair loop),
 * included by cohesion_model_liquid_migration.h so LIGGGHTS' compute_force inlines them.
 * They only route each contact to the bridge law (bridge_law.h), the pair life cycle
 * (bridge_life_cycle.h) or the wall bridges (wall_bridges.h).  Equation numbers: docs/model.md §3. */
#ifndef WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_INLINE_H
#define WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_INLINE_H

#include "atom.h"
#include "bridge_force.h"
#include "bridge_law.h"
#include "fix_property_atom.h"
#include "wall_bridges.h"
#include <cmath>

namespace LIGGGHTS {
namespace ContactModels {

// always_inline: called for every touching pair; as an out-of-line call its register saves
// and restores cost about a third of its work (cachegrind)
inline __attribute__((always_inline)) void CohesionModel<COHESION_LIQUID_MIGRATION>::surfacesIntersect(
    SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces)
{
  if (sidata.is_wall) {
    walls.contact(sidata, true, sidata.en, i_forces, history_offset);
    return;
  }

  double *h = &sidata.contact_history[history_offset];
  const double Vb = h[0];
  const int i = sidata.i, j = sidata.j;
  const bool own_j = j < atom->nlocal;
  if (Vb > 0.) {
    // touching and wet: constant force 2 pi r gamma cos(theta), r = 2 R1 R2/(R1+R2) (3.2)
    const double reff = wetshear::bridge_law::effective_radius(sidata.radi, sidata.radj);
    const double F0 = wetshear::bridge_law::contact_force(reff, params.forceFactor[params.pairIndex(sidata.itype, sidata.jtype)]);
    wetshear::apply_pair_force(F0, sidata.en, i_forces, j_forces);
    if (sidata.contact_flags) *sidata.contact_flags |= CONTACT_COHESION_MODEL;
    if (pairs.active) pairs.recordSurvivor(h, sidata.contact_flags, i, j, own_j, Vb);
  } else if (pairs.active) {
    // dry contact: candidate for formation (3.1) if either film can give, decided in endPass
    // films of owned atoms and of ghosts (forward-communicated in beginPass): the same
    // snapshot on every copy of the pair; they change only in endPass and the wall fixes
    const double *film = liquid.film->vector_atom;
    if (film[i] > params.minBridgeVolume || film[j] > params.minBridgeVolume)
      pairs.recordFormationCandidate(h, sidata.contact_flags, i, j, own_j, liquid.passSums());
  }
}

// Called for every pair within the contact_distance_factor range that does not touch: dry
// pairs (the common case) return here, inlined into the pair loop without a call
inline __attribute__((always_inline)) void CohesionModel<COHESION_LIQUID_MIGRATION>::surfacesClose(
    SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces)
{
  if (!scdata.contact_history) return;
  const double Vb = scdata.contact_history[history_offset];
  if (!(Vb > 0.)) return;  // dry and separated: nothing
  wetSurfacesClose(scdata, Vb, i_forces, j_forces);
}

inline __attribute__((noinline)) void CohesionModel<COHESION_LIQUID_MIGRATION>::wetSurfacesClose(
    SurfacesCloseData &scdata, const double Vb, ForceData &i_forces, ForceData &j_forces)
{
  double *h = &scdata.contact_history[history_offset];
  // LIGGGHTS leaves r, en of the last touching pair in scdata: recompute them from rsq, delta
  const double r = std::sqrt(scdata.rsq);
  const double dn = std::sqrt(scdata.delta[0] * scdata.delta[0] + scdata.delta[1] * scdata.delta[1] +
                              scdata.delta[2] * scdata.delta[2]);
  const double en[3] = {scdata.delta[0] / dn, scdata.delta[1] / dn, scdata.delta[2] / dn};
  if (scdata.is_wall) {
    walls.contact(scdata, false, en, i_forces, history_offset);
    return;
  }
  const int i = scdata.i, j = scdata.j;
  const bool own_j = j < atom->nlocal;
  const int tt = params.pairIndex(scdata.itype, scdata.jtype);
  const double s = r - scdata.radsum;  // radsum = R1 + R2 of this pair (docs/model.md §3.2)
  const double sc = wetshear::bridge_law::rupture_distance(params.ruptureFactor[tt], Vb);
  if (s > sc) {
    // rupture: half to each side, shared out in endPass (3.3)
    if (pairs.active)
      pairs.recordRupture(h, scdata.contact_flags, i, j, own_j, Vb, liquid.passSums(), liquid.events->array_atom);
    return;
  }
  const double reff = wetshear::bridge_law::effective_radius(scdata.radi, scdata.radj);
  const double F0 = wetshear::bridge_law::contact_force(reff, params.forceFactor[tt]);
  wetshear::apply_pair_force(wetshear::bridge_law::willett_force(F0, s, reff, Vb), en, i_forces, j_forces);
  scdata.has_force_update = true;
  if (scdata.contact_flags) *scdata.contact_flags |= CONTACT_COHESION_MODEL;
  if (pairs.active) pairs.recordSurvivor(h, scdata.contact_flags, i, j, own_j, Vb);
}

}  // namespace ContactModels
}  // namespace LIGGGHTS

#endif
