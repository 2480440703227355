// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: trims LIGGGHTS' granular pair list of the dry far pairs that are only listed
 * because the liquid/migration model raised the contact_distance_factor (see the .cpp). */
#ifndef WETSHEAR_DRY_PAIR_COMPACTION_H
#define WETSHEAR_DRY_PAIR_COMPACTION_H

namespace LAMMPS_NS { class LAMMPS; class NeighList; }

namespace wetshear {

// Removes, in place and keeping the order of the rest, every entry (i, j) of the pair list
// whose bridge volume history value (at vb_offset within the entry's history) is zero and
// whose centres are farther apart than r_i + r_j + skin.  Must run on the step of the build
// (positions as they were at the build).  Returns the number of entries removed.
long compact_dry_far_pairs(LAMMPS_NS::NeighList *list, double **x, const double *radius,
                           double skin, int vb_offset);

// Calls compact_dry_far_pairs once per neighbour-list build, on the step of the build, on the
// list of pair_style gran (not hybrid: that list is kept in full).
class DryPairTrimmer {
public:
  // from beginPass of the pair instance, every force pass; enabled = trimDryPairs
  void atBuild(LAMMPS_NS::LAMMPS *lmp, bool enabled, int vb_offset);

private:
  long long trimmed_build = -1;  // neighbor->ncalls when the pair list was last trimmed
};

}  // namespace wetshear

#endif
