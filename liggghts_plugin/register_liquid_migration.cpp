// SPDX-License-Identifier: GPL-2.0-or-later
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

using namespace LIGGGHTS;
using namespace LIGGGHTS::ContactModels;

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
