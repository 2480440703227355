// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: reading, checking and tabulating the liquid/migration parameters (see the header). */
#include "liquid_parameters.h"
#include "bridge_law.h"
#include "plugin_error.h"

#include "atom.h"
#include "error.h"
#include "fix.h"
#include "fix_property_global.h"
#include "lammps.h"
#include "modify.h"
#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace LAMMPS_NS;

namespace wetshear {

const char *const LIQUID_MIGRATION_CALLER = "cohesion model liquid/migration";

double LiquidParameters::maxContactAngle() const
{
  double thetamax = 0.;
  for (size_t t = 1; t < contactAngle.size(); t++) thetamax = std::max(thetamax, contactAngle[t]);
  return thetamax;
}

namespace {

// theta_ab = (theta_a + theta_b)/2; rupture factor 1 + theta/2; 2 pi gamma cos(theta) (docs/model.md §3.2)
void tabulate_type_pairs(LiquidParameters &p)
{
  const int n = (int)p.contactAngle.size();
  p.ntab = n;
  p.ruptureFactor.assign(n * n, 1.);
  p.forceFactor.assign(n * n, 0.);
  for (int a = 1; a < n; a++)
    for (int b = 1; b < n; b++) {
      const double th = bridge_law::pair_angle(p.contactAngle[a], p.contactAngle[b]);
      p.ruptureFactor[a * n + b] = bridge_law::rupture_factor(th);
      p.forceFactor[a * n + b] = bridge_law::force_per_radius(p.surfaceTension, th);
    }
}

}  // namespace

void read_liquid_parameters(LAMMPS *lmp, LiquidParameters &p)
{
  Modify *modify = lmp->modify;
  Error *error = lmp->error;
  const char *CALLER = LIQUID_MIGRATION_CALLER;
  auto scalar = [&](const char *name, bool required, double dflt) -> double {
    Fix *f = modify->find_fix_property(name, "property/global", "scalar", 0, 0, CALLER, false);
    if (!f) {
      if (required) fail_all(error, FLERR, "liquid/migration: missing fix property/global %s (scalar)", name);
      return dflt;
    }
    return static_cast<FixPropertyGlobal *>(f)->compute_scalar();
  };
  auto invalid = [&](const char *name, double v, const char *rule) {
    fail_all(error, FLERR, "liquid/migration: invalid %s = %g (%s)", name, v, rule);
  };

  p.surfaceTension = scalar("surfaceTension", true, 0.);
  if (!(p.surfaceTension >= 0.)) invalid("surfaceTension", p.surfaceTension, "must be >= 0 N/m");
  p.maxBridgeVolume = scalar("maxBridgeVolume", true, 0.);
  if (!(p.maxBridgeVolume > 0.)) invalid("maxBridgeVolume", p.maxBridgeVolume, "must be > 0 m^3");
  p.minBridgeVolume = scalar("minBridgeVolume", false, 0.);
  if (!(p.minBridgeVolume >= 0. && p.minBridgeVolume < p.maxBridgeVolume))
    invalid("minBridgeVolume", p.minBridgeVolume, "must be >= 0 and < maxBridgeVolume");
  p.chi = scalar("distributionCoefficient", false, 1.);
  if (!(p.chi >= 0. && p.chi <= 1.)) invalid("distributionCoefficient", p.chi, "must be in [0, 1]");
  // the on/off flags are keywords of the pair style since 2026-12 (registerSettings); a deck
  // that still sets them as fix property/global would silently get the defaults
  for (const char *flag : {"stopOnLostLiquid", "trimDryPairs"})
    if (modify->find_fix_property(flag, "property/global", "scalar", 0, 0, CALLER, false))
      fail_all(error, FLERR, "liquid/migration: %s is a keyword of pair_style gran (and fix wall/gran), "
               "not a fix property/global: write `cohesion liquid/migration %s on` (or off) and remove the "
               "fix property/global %s", flag, flag, flag);

  const int ntypes = lmp->atom->ntypes;
  Fix *fa = modify->find_fix_property("contactAngle", "property/global", "peratomtype", 0, 0, CALLER, false);
  if (!fa) error->all(FLERR, "liquid/migration: missing fix property/global contactAngle (peratomtype, degrees)");
  FixPropertyGlobal *ca = static_cast<FixPropertyGlobal *>(
      modify->find_fix_property("contactAngle", "property/global", "peratomtype", ntypes, 0, CALLER));
  p.contactAngle.assign(ntypes + 1, 0.);
  for (int t = 1; t <= ntypes; t++) {
    const double deg = ca->compute_vector(t - 1);
    if (!(deg >= 0. && deg < 90.))
      fail_all(error, FLERR, "liquid/migration: invalid contactAngle = %g for atom type %d (must be in [0, 90) degrees)",
               deg, t);
    p.contactAngle[t] = deg * M_PI / 180.;
  }
  tabulate_type_pairs(p);
}

void check_atom_types(LAMMPS *lmp, const LiquidParameters &p)
{
  // every fix that brings atom types into the run (walls, meshes, insertions) reports them
  // through Fix::min_type/max_type (0: none); the tables cover 1..ntab-1 = 1..ntypes
  const int ntypes = p.ntab - 1;
  Modify *modify = lmp->modify;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *f = modify->fix[k];
    const int tmin = f->min_type(), tmax = f->max_type();
    const int bad = (tmax > ntypes) ? tmax : (tmin < 0) ? tmin : 0;
    if (bad == 0) continue;
    fail_all(lmp->error, FLERR, "liquid/migration: fix %s (%s) uses atom type %d, but contactAngle and the "
             "other per-type parameters cover atom types 1..%d only (create_box): raise the number of "
             "types in create_box and give contactAngle one value per type", f->id, f->style, bad, ntypes);
  }
}

}  // namespace wetshear
