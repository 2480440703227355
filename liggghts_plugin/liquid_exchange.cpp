// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: per-particle liquid properties, their communication and the lost-liquid
 * bookkeeping of the liquid/migration model (see the header). */
#include "liquid_exchange.h"
#include "liquid_parameters.h"
#include "plugin_error.h"

#include "atom.h"
#include "error.h"
#include "fix_property_atom.h"
#include "modify.h"
#include "update.h"
#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace LAMMPS_NS;

namespace wetshear {

namespace {
const char *EXCH = "liquidMigrationExchange";

// A particle's pair-bridge share from the end of the last step and what its contacts account
// for this step are sums of the same half-volumes V_b/2, possibly in another order (list
// rebuilds): they differ by round-off, ~1e-16 relative per term.  A lost bridge removes its
// whole V_b/2.  1e-9 relative is far above that round-off and below any lost bridge that holds
// more than 1e-9 of the particle's bridge liquid.
constexpr double LOST_LIQUID_RTOL = 1e-9;
}  // namespace

void LiquidExchange::createPerAtomProperties()
{
  struct Spec { const char *name; const char *style; const char *restart; const char *ghost; int nval; };
  const Spec specs[] = {
      {"liquidFilmVolume", "scalar", "yes", "yes", 1},
      {"liquidBridgeShare", "scalar", "yes", "no", 1},
      {"liquidPairShare", "scalar", "yes", "no", 1},
      {"liquidWallBridge", "scalar", "yes", "no", 1},
      {"liquidLost", "scalar", "yes", "no", 1},
      {"liquidBridgeEvents", "vector", "yes", "no", EVENT_COLUMNS},
      {EXCH, "vector", "no", "yes", PASS_NSUMS},
  };
  for (const Spec &s : specs) {
    if (modify->find_fix_property(s.name, "property/atom", s.style, 0, 0, LIQUID_MIGRATION_CALLER, false)) continue;
    if (modify->find_fix(s.name) >= 0)
      fail_all(error, FLERR, "liquid/migration: fix ID %s exists but is not a fix property/atom %s %s",
               s.name, s.name, s.style);
    std::vector<const char *> args = {s.name, "all", "property/atom", s.name, s.style, s.restart, s.ghost, "no"};
    for (int k = 0; k < s.nval; k++) args.push_back("0");
    modify->add_fix((int)args.size(), const_cast<char **>(args.data()));
  }
}

void LiquidExchange::findPerAtomProperties()
{
  auto find = [&](const char *name, const char *style, int len) {
    return static_cast<FixPropertyAtom *>(
        modify->find_fix_property(name, "property/atom", style, len, 0, LIQUID_MIGRATION_CALLER));
  };
  film = find("liquidFilmVolume", "scalar", 0);
  share = find("liquidBridgeShare", "scalar", 0);
  pairshare = find("liquidPairShare", "scalar", 0);
  wallshare = find("liquidWallBridge", "scalar", 0);
  lost = find("liquidLost", "scalar", 0);
  events = find("liquidBridgeEvents", "vector", EVENT_COLUMNS);
  exch = find(EXCH, "vector", PASS_NSUMS);
  if (film->comm_forward != 1)
    error->all(FLERR, "liquid/migration: fix liquidFilmVolume must communicate to ghosts "
               "(fix liquidFilmVolume all property/atom liquidFilmVolume scalar yes yes no 0)");
}

void LiquidExchange::beginPass()
{
  // the films of the ghosts must be this step's (LIGGGHTS does not communicate fix
  // property/atom at borders, and owners changed films in the last endPass and wall fixes);
  // the per-atom sums of the pair loop start from zero for the owned atoms (ghost entries
  // are never added to: they are filled by the forward communication in endPass)
  film->do_forward_comm();
  double **x = exch->array_atom;
  const int nlocal = atom->nlocal;
  for (int p = 0; p < nlocal; p++) x[p][PASS_RELEASED] = x[p][PASS_NWET] = x[p][PASS_NFORM] = 0.;
}

bool LiquidExchange::anyRankHasEvents(bool local_events)
{
  int events_local = local_events ? 1 : 0, events_all = 0;
  MPI_Allreduce(&events_local, &events_all, 1, MPI_INT, MPI_MAX, world);
  return events_all != 0;
}

void LiquidExchange::sendPassSums() { exch->do_forward_comm(); }

void LiquidExchange::closeStep(const double *seen, const double *held_now, bool stop_on_lost)
{
  checkLost(seen, stop_on_lost);
  const int nlocal = atom->nlocal;
  double *ps = pairshare->vector_atom;
  double *sh = share->vector_atom;
  const double *ws = wallshare->vector_atom;
  for (int p = 0; p < nlocal; p++) {
    ps[p] = held_now[p];
    sh[p] = held_now[p] + ws[p];
  }
}

// Lost liquid = pair-bridge share held at the start of the step that no evaluated contact
// accounted for (a wet pair that left LIGGGHTS' evaluation range unruptured).
void LiquidExchange::checkLost(const double *seen, bool stop_on_lost)
{
  const int nlocal = atom->nlocal;
  const double *ps = pairshare->vector_atom;
  double *lst = lost->vector_atom;
  int nlost = 0;
  for (int p = 0; p < nlocal; p++) {
    const double missing = ps[p] - seen[p];
    if (std::fabs(missing) > LOST_LIQUID_RTOL * std::max(ps[p], seen[p])) {
      lst[p] += missing;
      if (missing > 0.) nlost++;
    }
  }
  if (stop_on_lost) {
    int nlost_all = 0;
    MPI_Allreduce(&nlost, &nlost_all, 1, MPI_INT, MPI_SUM, world);
    if (nlost_all > 0)
      fail_all(error, FLERR, "liquid/migration: %d particle(s) lost bridge liquid at step " BIGINT_FORMAT
               " (wet pair left the neighbour list before rupture; stopOnLostLiquid on)", nlost_all, update->ntimestep);
  }
}

}  // namespace wetshear
