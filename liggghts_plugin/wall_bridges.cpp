// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: particle-wall bridges (see the header). */
#include "wall_bridges.h"
#include "bridge_force.h"
#include "bridge_law.h"
#include "liquid_exchange.h"
#include "liquid_parameters.h"

#include <algorithm>
#include <cmath>

namespace wetshear {

void WallBridges::contact(LIGGGHTS::ContactModels::SurfacesCloseData &scdata, bool touching, const double en[3],
                          LIGGGHTS::ContactModels::ForceData &i_forces, int history_offset) const
{
  if (!scdata.contact_history) return;
  double *h = &scdata.contact_history[history_offset];
  const double Vb = h[0];
  const int i = scdata.i;
  const bool mutate = scdata.computeflag && scdata.shearupdate;
  // jtype = the wall's atom type, within the tables (check_atom_types at init)
  const int tt = p.pairIndex(scdata.itype, scdata.jtype);
  const double reff = bridge_law::wall_effective_radius(scdata.radi);
  const double F0 = bridge_law::contact_force(reff, p.forceFactor[tt]);
  if (touching) {
    if (Vb > 0.) {
      apply_wall_force(F0, en, scdata.area_ratio, i_forces);
    } else if (mutate) {
      // formation (3.1): the particle's film above V_min, up to V_max
      double *film = liquid.film->vector_atom;
      const double avail = film[i] - p.minBridgeVolume;
      if (avail > p.minBridgeVolume && avail > 0.) {
        const double V = std::min(avail, p.maxBridgeVolume);
        h[0] = V;
        film[i] -= V;
        liquid.wallshare->vector_atom[i] += V;
        liquid.share->vector_atom[i] += V;
        liquid.events->array_atom[i][EVENT_FORMED] += 1.;
      }
    }
    return;
  }
  if (!(Vb > 0.)) return;
  const double s = std::sqrt(scdata.rsq) - scdata.radi;
  const double sc = bridge_law::rupture_distance(p.ruptureFactor[tt], Vb);
  if (s > sc) {
    // rupture: all of the bridge back to the particle's film
    if (mutate) {
      h[0] = 0.;
      liquid.film->vector_atom[i] += Vb;
      liquid.wallshare->vector_atom[i] -= Vb;
      liquid.share->vector_atom[i] -= Vb;
      liquid.events->array_atom[i][EVENT_RUPTURED] += 1.;
    }
    return;
  }
  apply_wall_force(bridge_law::willett_force(F0, s, reff, Vb), en, scdata.area_ratio, i_forces);
  scdata.has_force_update = true;
}

}  // namespace wetshear
