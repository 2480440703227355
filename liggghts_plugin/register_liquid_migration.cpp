/* wetshear: registers the cohesion model "liquid/migration" with LIGGGHTS' runtime factories
 * when the shared library is loaded (LD_PRELOAD on the stock liggghts executable).
 * Supported combinations (pair_style gran and fix wall/gran):
 *   model hooke | hooke/stiffness | hertz | hertz/stiffness, tangential history,
 *   cohesion liquid/migration, no rolling friction, surface default;
 *   and hertz | hooke/stiffness with rolling_friction cdt | epsd2.
 */
#include "fix_insert_stream.h"
#include "contact_models.h"
#include "cohesion_model_liquid_migration.h"
#include "pair_gran_base.h"
#include "fix_wall_gran_base.h"
#include "granular_pair_style.h"
#include "granular_wall.h"
#include "pair_loop_liquid_migration.h"

using namespace LIGGGHTS;
using namespace LIGGGHTS::ContactModels;

// The pair loop of each registered combination is the plugin's copy of LIGGGHTS' loop with
// the early skip of out-of-range neighbours (pair_loop_liquid_migration.h).  Explicit
// specialisations of the member: declared before the styles are instantiated below.
#define WETSHEAR_PAIR_LOOP(NORMAL, TANGENTIAL, ROLLING)                                              \
  namespace LIGGGHTS { namespace PairStyles {                                                      \
  template <>                                                                                      \
  void Granular<ContactModel<GranStyle<NORMAL, TANGENTIAL, COHESION_LIQUID_MIGRATION, ROLLING,     \
                                       SURFACE_DEFAULT> > >::compute_force(PairGran *pg, int eflag, \
                                                                          int vflag, int addflag) \
  {                                                                                                \
    liquid_migration_pair_loop(lmp, pg, cmodel, aligned_sidata, aligned_i_forces, aligned_j_forces, \
                               eflag, vflag, addflag);                                             \
  }                                                                                                \
  } }
WETSHEAR_PAIR_LOOP(HOOKE_STIFFNESS, TANGENTIAL_HISTORY, ROLLING_OFF)
WETSHEAR_PAIR_LOOP(HOOKE, TANGENTIAL_HISTORY, ROLLING_OFF)
WETSHEAR_PAIR_LOOP(HERTZ, TANGENTIAL_HISTORY, ROLLING_OFF)
WETSHEAR_PAIR_LOOP(HERTZ_STIFFNESS, TANGENTIAL_HISTORY, ROLLING_OFF)
WETSHEAR_PAIR_LOOP(HERTZ, TANGENTIAL_HISTORY, ROLLING_CDT)
WETSHEAR_PAIR_LOOP(HERTZ, TANGENTIAL_HISTORY, ROLLING_EPSD2)
WETSHEAR_PAIR_LOOP(HOOKE_STIFFNESS, TANGENTIAL_HISTORY, ROLLING_CDT)
WETSHEAR_PAIR_LOOP(HOOKE_STIFFNESS, TANGENTIAL_HISTORY, ROLLING_EPSD2)
#undef WETSHEAR_PAIR_LOOP

namespace {

template <typename T>
PairStyles::IGranularPairStyle *create_pair(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::PairGran *parent, int64_t hash)
{ return new T(lmp, parent, hash); }

template <typename T>
Walls::IGranularWall *create_wall(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::FixWallGran *parent, int64_t hash)
{ return new T(lmp, parent, hash); }

template <int NORMAL, int TANGENTIAL, int ROLLING = ROLLING_OFF>
void register_combination()
{
  typedef GranStyle<NORMAL, TANGENTIAL, COHESION_LIQUID_MIGRATION, ROLLING, SURFACE_DEFAULT> Style;
  typedef ContactModel<Style> CModel;
  PairStyles::Factory::instance().addStyle("gran", Style::HASHCODE, &create_pair<PairStyles::Granular<CModel> >);
  Walls::Factory::instance().addStyle("gran", Style::HASHCODE, &create_wall<Walls::Granular<CModel> >);
}

struct Registrar {
  Registrar()
  {
    ContactModels::Factory::instance().addCohesionModel("liquid/migration", COHESION_LIQUID_MIGRATION);
    register_combination<HOOKE_STIFFNESS, TANGENTIAL_HISTORY>();
    register_combination<HOOKE, TANGENTIAL_HISTORY>();
    register_combination<HERTZ, TANGENTIAL_HISTORY>();
    register_combination<HERTZ_STIFFNESS, TANGENTIAL_HISTORY>();
    register_combination<HERTZ, TANGENTIAL_HISTORY, ROLLING_CDT>();
    register_combination<HERTZ, TANGENTIAL_HISTORY, ROLLING_EPSD2>();
    register_combination<HOOKE_STIFFNESS, TANGENTIAL_HISTORY, ROLLING_CDT>();
    register_combination<HOOKE_STIFFNESS, TANGENTIAL_HISTORY, ROLLING_EPSD2>();
  }
} registrar;

}  // namespace
