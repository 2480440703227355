// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: in-place trimming of the granular pair list (docs/plugin.md, "Cost").
 *
 * The rupture distance of V_max (docs/model.md §3.2) forces the contact_distance_factor f > 1, and
 * LIGGGHTS then lists every pair closer than f (r_i + r_j) + skin.  A pair that is dry
 * (V_b = 0) and farther apart than r_i + r_j + skin at the build cannot touch before the next
 * build (LIGGGHTS rebuilds before any particle has moved skin/2), so it can neither form a
 * bridge (3.1: only on contact) nor feel a force; with f = 1 stock LIGGGHTS would not list it
 * at all.  Dropping such entries leaves the pair loop with the touching pairs, the pairs
 * within the skin and the wet pairs, which is where nearly all of the extra cost of the
 * larger factor went.  Wet pairs are never dropped: they stay listed up to f (r_i + r_j) +
 * skin, so a stretched bridge still reaches its rupture distance inside the list.
 *
 * The list keeps one int (neighbour index), one int (contact flags) and dnum doubles
 * (contact history) per entry, in three parallel arrays per atom; all three are compacted
 * together, so LIGGGHTS' fix contact/history reads a consistent list at the next exchange.
 */
#include "dry_pair_compaction.h"

#include "atom.h"
#include "force.h"
#include "lammps.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_gran.h"
#include "update.h"

namespace wetshear {

long compact_dry_far_pairs(LAMMPS_NS::NeighList *list, double **x, const double *radius,
                           double skin, int vb_offset)
{
  LAMMPS_NS::NeighList *hist = list ? list->listgranhistory : 0;
  if (!hist || !hist->firstneigh || !hist->firstdouble) return 0;
  const int dnum = hist->dnum;
  long removed = 0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    int *jlist = list->firstneigh[i];
    int *flags = hist->firstneigh[i];
    double *h = hist->firstdouble[i];
    const int jnum = list->numneigh[i];
    int kept = 0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double *hj = &h[dnum * jj];
      if (!(hj[vb_offset] > 0.)) {
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double reach = radius[i] + radius[j] + skin;
        if (dx * dx + dy * dy + dz * dz > reach * reach) continue;  // dry and out of reach
      }
      if (kept != jj) {
        jlist[kept] = jlist[jj];
        flags[kept] = flags[jj];
        for (int d = 0; d < dnum; d++) h[dnum * kept + d] = hj[d];
      }
      kept++;
    }
    removed += jnum - kept;
    list->numneigh[i] = kept;
  }
  return removed;
}

void DryPairTrimmer::atBuild(LAMMPS_NS::LAMMPS *lmp, bool enabled, int vb_offset)
{
  LAMMPS_NS::Neighbor *neighbor = lmp->neighbor;
  if (!enabled || neighbor->ncalls == trimmed_build) return;
  trimmed_build = neighbor->ncalls;
  if (neighbor->ago != 0 || neighbor->lastcall != lmp->update->ntimestep) return;  // positions moved since
  LAMMPS_NS::PairGran *pg = dynamic_cast<LAMMPS_NS::PairGran *>(lmp->force->pair);
  if (!pg || !pg->list) return;  // e.g. pair_style hybrid: keep the full list
  compact_dry_far_pairs(pg->list, lmp->atom->x, lmp->atom->radius, neighbor->skin, vb_offset);
}

}  // namespace wetshear
