/* wetshear: cohesion model "liquid/migration" for LIGGGHTS 3.8 (built out of tree).
 *
 * Physics: MODEL.md section 3 (docs/plugin.md is the user reference):
 *   3.1 bridge formation on contact from the two films, capped at V_max,
 *   3.2 Willett's simplified capillary force, rupture at s_c = (1 + theta/2) V_b^(1/3),
 *   3.3 rupture redistribution to the neighbouring wet bridges, in a deterministic
 *       two-pass form (accumulate per particle in the pair loop, forward-communicate,
 *       share out in endPass) that is independent of the domain decomposition.
 * Per contact: one history value, the bridge volume V_b (m^3), first value of the model.
 * Per particle: fix property/atom liquidFilmVolume, liquidBridgeShare, liquidLost (+ internal).
 */
#ifndef WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_H
#define WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_H

#include "contact_models.h"
#include "cohesion_model_base.h"
#include <vector>

namespace LAMMPS_NS { class FixPropertyAtom; }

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

  struct BridgeRef { double *hist; int *flags; int i, j; };

  void createPerAtomProperties();
  void findPerAtomProperties();
  void readParameters();
  void ensurePassBuffers();
  void compactPairList();
  void checkLost(int nlocal, const double *pairshare);
  double pairAngle(int itype, int jtype) const;
  void tabulateAngles();
  void applyForce(double F, const double en[3], double area_ratio, bool is_wall,
                  ForceData &i_forces, ForceData &j_forces) const;
  void wallContact(SurfacesCloseData &scdata, bool touching, const double en[3],
                   ForceData &i_forces, ForceData &j_forces);

  int history_offset;
  bool is_wall_model;

  // parameters (SI; angles in radians)
  double surfaceTension, maxBridgeVolume, minBridgeVolume, chi;
  std::vector<double> contactAngle;   // per atom type, index 1..ntypes
  int ntab;                           // ntypes + 1
  std::vector<double> ruptureFactor;  // [a*ntab+b]: 1 + theta_ab/2
  std::vector<double> forceFactor;    // [a*ntab+b]: 2 pi gamma cos(theta_ab)
  bool stopOnLost;
  bool trimDryPairs;   // drop dry far pairs from the pair list at each build (dry_pair_compaction.cpp)

  // per-atom properties (fix ID = property name)
  FixPropertyAtom *fix_film;       // liquidFilmVolume   (user input, restart)
  FixPropertyAtom *fix_share;      // liquidBridgeShare  (half of each pair bridge + all wall bridges)
  FixPropertyAtom *fix_pairshare;  // liquidPairShare    (internal: half of each pair bridge)
  FixPropertyAtom *fix_wallshare;  // liquidWallBridge   (internal: all wall bridges)
  FixPropertyAtom *fix_lost;       // liquidLost         (liquid of wet pairs that vanished unruptured)
  FixPropertyAtom *fix_events;     // liquidBridgeEvents [formations, ruptures]: 1/2 per pair side, 1 per wall bridge
  FixPropertyAtom *fix_exch;       // liquidMigrationExchange (internal, ghost comm: film, released, n_wet, n_form)

  // pass state (pair instance only)
  bool pass_active;
  long long compacted_builds;  // neighbor->ncalls when the pair list was last trimmed
  int n_released;  // ruptures seen by this rank in the current pass
  std::vector<BridgeRef> wet, form;
  std::vector<double> seen, credit, debit, newshare;
};

}  // namespace ContactModels
}  // namespace LIGGGHTS

#include "cohesion_model_liquid_migration_inline.h"

#endif
