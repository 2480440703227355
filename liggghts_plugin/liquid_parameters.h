// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the parameters of the liquid/migration model (docs/plugin.md, "LIGGGHTS syntax"),
 * the physical ones read from the fix property/global values at every init, checked with a
 * one-line error that names the property, and tabulated per atom-type pair for the bridge law
 * (bridge_law.h); the two on/off flags are pair-style keywords, parsed by LIGGGHTS' Settings
 * (CohesionModel::registerSettings) before the first init. */
#ifndef WETSHEAR_LIQUID_PARAMETERS_H
#define WETSHEAR_LIQUID_PARAMETERS_H

#include <vector>

namespace LAMMPS_NS { class LAMMPS; }

namespace wetshear {

// caller name in LIGGGHTS' own messages about missing or mis-sized fix properties
extern const char *const LIQUID_MIGRATION_CALLER;

struct LiquidParameters {
  double surfaceTension = 0.;   // gamma, N/m
  double maxBridgeVolume = 0.;  // V_max, m^3
  double minBridgeVolume = 0.;  // V_min, m^3
  double chi = 1.;              // distribution coefficient of ruptured liquid (docs/model.md §3.3)
  bool stopOnLost = false;      // keyword stopOnLostLiquid: stop the run at the first lost liquid
  bool trimDryPairs = true;     // keyword trimDryPairs (pair style only): drop dry far pairs from the pair list at each build (dry_pair_compaction.h)
  std::vector<double> contactAngle;  // theta per atom type (radians), index 1..ntypes

  // per type pair [a * ntab + b], a, b in 1..ntypes: every type a run can use (checkTypes)
  int ntab = 0;                       // ntypes + 1
  std::vector<double> ruptureFactor;  // 1 + theta_ab / 2
  std::vector<double> forceFactor;    // 2 pi gamma cos(theta_ab), N/m

  int pairIndex(int itype, int jtype) const { return itype * ntab + jtype; }
  double maxContactAngle() const;
};

// Reads and checks every parameter and tabulates the type-pair factors (error->all on a missing
// or invalid value, naming it).  Collective only through error->all.
void read_liquid_parameters(LAMMPS_NS::LAMMPS *lmp, LiquidParameters &p);

// Stops the run (error->all, once at init) if a fix uses an atom type outside 1..ntypes, the
// range the per-type tables cover: the pair loop then indexes them without a check.  Particle
// types are in that range by construction (LAMMPS checks create_atoms, read_data, set type).
void check_atom_types(LAMMPS_NS::LAMMPS *lmp, const LiquidParameters &p);

}  // namespace wetshear

#endif
