// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the cut-off of the liquid/migration model (see the header). */
#include "rupture_range.h"
#include "bridge_law.h"
#include "liquid_parameters.h"
#include "plugin_error.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_wall_gran.h"
#include "modify.h"
#include "neighbor.h"
#include "property_registry.h"
#include <mpi.h>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;

namespace wetshear {

void register_rupture_range(LAMMPS *lmp, ::PropertyRegistry &registry, const LiquidParameters &p, bool is_wall)
{
  Atom *atom = lmp->atom;
  Error *error = lmp->error;
  Modify *modify = lmp->modify;
  Neighbor *neighbor = lmp->neighbor;

  // cut-off: s_c(V_max) (docs/model.md §3.2, no radius in it) must stay inside the range of surfacesClose,
  // pairs s < (cdf-1)(r_i+r_j), walls gap < (cdf-1) r_i: bounded below at r_min for unequal radii
  double rmin_local = std::numeric_limits<double>::max();
  for (int i = 0; i < atom->nlocal; i++) rmin_local = std::min(rmin_local, atom->radius[i]);
  double rmin = 0.;
  MPI_Allreduce(&rmin_local, &rmin, 1, MPI_DOUBLE, MPI_MIN, lmp->world);
  const double rreg = registry.min_radius();
  if (rreg > 0. && rreg < rmin) rmin = rreg;
  if (!(rmin > 0. && rmin < std::numeric_limits<double>::max()))
    error->all(FLERR, "liquid/migration: no particle radius known at init (create or insert particles before the first run)");
  const double scmax =
      bridge_law::rupture_distance(bridge_law::rupture_factor(p.maxContactAngle()), p.maxBridgeVolume);
  const double reach = is_wall ? rmin : 2. * rmin;
  const double cdf = 1. + RUPTURE_RANGE_MARGIN * scmax / reach;
  if (is_wall) {
    // a primitive wall keeps its own particle list with the neighbour skin as threshold
    // (fix_wall_gran.cpp: buildNeighList(skin)), ignoring contact_distance_factor
    const double skin_needed = RUPTURE_RANGE_MARGIN * scmax;
    for (int k = 0; k < modify->nfix; k++) {
      if (strcmp(modify->fix[k]->style, "wall/gran") != 0) continue;
      FixWallGran *fw = dynamic_cast<FixWallGran *>(modify->fix[k]);
      if (fw && !fw->is_mesh_wall() && fw->contact_match("cohesion", "liquid/migration") &&
          neighbor->skin < skin_needed)
        fail_all(error, FLERR, "liquid/migration: primitive fix wall/gran %s only sees particles within the neighbor "
                 "skin (%g m); wall bridges rupture up to s_c(V_max) = %g m: use a neighbor skin >= %g m",
                 modify->fix[k]->id, neighbor->skin, scmax, skin_needed);
    }
  }
  neighbor->register_contact_dist_factor(cdf);
  if (lmp->comm->me == 0) {
    char msg[256];
    snprintf(msg, sizeof msg, "liquid/migration (%s): s_c(V_max) = %g m, r_min = %g m -> contact_distance_factor >= %.6g (now %.6g)\n",
             is_wall ? "wall" : "pair", scmax, rmin, cdf, neighbor->contactDistanceFactor);
    if (lmp->screen) fputs(msg, lmp->screen);
    if (lmp->logfile) fputs(msg, lmp->logfile);
  }
}

}  // namespace wetshear
