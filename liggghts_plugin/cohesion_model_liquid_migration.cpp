// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the liquid/migration cohesion model's LIGGGHTS hooks (see the header for the units
 * they wire together, docs/plugin.md for the rules).  Equation numbers: docs/model.md §3.
 *
 * Conservation under domain decomposition (LIGGGHTS newton_pair off): an owned/ghost pair is
 * evaluated on both ranks, each with its own copy of V_b, a periodic pair twice on one rank;
 * all changes of V_b are decided in endPass from data that is identical on every copy
 * (bridge_life_cycle.h, liquid_exchange.h).
 */
#include "cohesion_model_liquid_migration.h"
#include "rupture_range.h"

#include "atom.h"

using namespace LAMMPS_NS;

namespace LIGGGHTS {
namespace ContactModels {

CohesionModel<COHESION_LIQUID_MIGRATION>::CohesionModel(LAMMPS *lmp, IContactHistorySetup *hsetup,
                                                        ContactModelBase *cmb)
    : CohesionModelBase(lmp, hsetup, cmb), history_offset(0), is_wall_model(cmb ? cmb->is_wall() : false),
      liquid(lmp), walls(params, liquid)
{
  // bridge volume V_b (m^3); symmetric ("0"): both copies of a pair hold the same value
  history_offset = hsetup->add_history_value("liquidBridgeVolume", "0");
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::registerSettings(Settings &settings)
{
  // on/off keywords after the model names of pair_style gran / fix wall/gran (docs/plugin.md
  // "Parameters"); LIGGGHTS writes the parsed value into the target at once
  settings.registerOnOff("stopOnLostLiquid", params.stopOnLost, false);
  // the wall instance keeps no pair list to trim: the keyword is not accepted there
  if (!is_wall_model) settings.registerOnOff("trimDryPairs", params.trimDryPairs, true);
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::postSettings(IContactHistorySetup *, ContactModelBase *)
{
  // create the per-atom properties when pair_style / fix wall/gran is parsed, so that
  // `set ... property/atom liquidFilmVolume` works and restart data is picked up
  liquid.createPerAtomProperties();
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::connectToProperties(PropertyRegistry &registry)
{
  wetshear::read_liquid_parameters(lmp, params);
  wetshear::check_atom_types(lmp, params);
  liquid.createPerAtomProperties();
  liquid.findPerAtomProperties();
  wetshear::register_rupture_range(lmp, registry, params, is_wall_model);
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::beginPass(SurfacesIntersectData &sidata, ForceData &, ForceData &)
{
  // once per neighbour-list build, on the step of the build: drop the dry pairs that only the
  // raised contact_distance_factor put into the list
  if (!is_wall_model) trimmer.atBuild(lmp, params.trimDryPairs, history_offset);
  pairs.active = sidata.computeflag && sidata.shearupdate;
  if (!pairs.active) return;
  pairs.begin(atom->nlocal);
  liquid.beginPass();
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::endPass(SurfacesIntersectData &, ForceData &, ForceData &)
{
  if (!pairs.active) return;
  pairs.active = false;
  const int nlocal = atom->nlocal;

  // quiet step (no rupture and no formation candidate on any rank): bridges, films and
  // shares are unchanged; only the lost-liquid check runs
  const bool events = liquid.anyRankHasEvents(pairs.hasLocalEvents());
  pairs.clearEventCount();
  if (!events) {
    liquid.closeStep(pairs.seenShares(), pairs.seenShares(), params.stopOnLost);  // the evaluated bridges are all there is
    return;
  }

  // n_wet of the owned atoms (only needed on steps with events), then all pass sums to the
  // ghosts (their films came in beginPass), then pass 2 of the life cycle
  pairs.countSurvivors(liquid.passSums(), nlocal);
  liquid.sendPassSums();
  pairs.shareOutAndForm(params, liquid.passSums(), liquid.film->vector_atom, liquid.events->array_atom, nlocal);
  liquid.closeStep(pairs.seenShares(), pairs.heldNow(), params.stopOnLost);
}

}  // namespace ContactModels
}  // namespace LIGGGHTS
