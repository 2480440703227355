// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the per-particle liquid state of the liquid/migration model (fix property/atom,
 * docs/plugin.md "Per-particle properties"), its communication between ranks, and the step's
 * bookkeeping: lost-liquid detection and the bridge shares held by each particle.
 *
 * Communication (LIGGGHTS newton_pair off; see bridge_life_cycle.h for the rule it serves):
 *  - beginPass: the films are forward-communicated, so both copies of an owned/ghost pair see
 *    the same films; the owned pass sums start from zero;
 *  - endPass, only on steps with a rupture or formation candidate on some rank (one
 *    MPI_Allreduce decides): the pass sums [released, n_wet, n_form] of the owners are
 *    forward-communicated to their ghosts.  Nothing is reverse-communicated: every owner's sums
 *    are complete after the pair loop. */
#ifndef WETSHEAR_LIQUID_EXCHANGE_H
#define WETSHEAR_LIQUID_EXCHANGE_H

#include "fix_property_atom.h"
#include "pass_sums.h"
#include "pointers.h"

namespace wetshear {

class LiquidExchange : protected LAMMPS_NS::Pointers {
public:
  explicit LiquidExchange(LAMMPS_NS::LAMMPS *lmp) : Pointers(lmp) {}

  // creates the missing fix property/atom (at pair_style / fix wall/gran and at every init, so
  // `set ... property/atom liquidFilmVolume` works and restart data is picked up)
  void createPerAtomProperties();
  // looks them up (every init: fixes may have been re-created) and checks the film comm
  void findPerAtomProperties();

  // beginPass of the step's real force pass: films to the ghosts, owned pass sums zeroed
  void beginPass();
  // true if any rank saw an event (collective: every rank calls it once per pass)
  bool anyRankHasEvents(bool local_events);
  // the owners' pass sums to their ghosts (collective)
  void sendPassSums();
  // end of the step: liquid of the pair-bridge share held at the start of the step that no
  // evaluated contact accounted for (seen) goes to liquidLost; then the shares become
  // held_now (pair bridges) + the wall bridges.  Stops the run on loss if asked to.
  void closeStep(const double *seen, const double *held_now, bool stop_on_lost);

  // the pass sums of owned atoms and ghosts, [atom][PassSum] (may move when atoms are added)
  double **passSums() const { return exch->array_atom; }

  // per-atom properties (fix ID = property name)
  LAMMPS_NS::FixPropertyAtom *film = nullptr;       // liquidFilmVolume   (user input, restart)
  LAMMPS_NS::FixPropertyAtom *share = nullptr;      // liquidBridgeShare  (half of each pair bridge + all wall bridges)
  LAMMPS_NS::FixPropertyAtom *pairshare = nullptr;  // liquidPairShare    (internal: half of each pair bridge)
  LAMMPS_NS::FixPropertyAtom *wallshare = nullptr;  // liquidWallBridge   (internal: all wall bridges)
  LAMMPS_NS::FixPropertyAtom *lost = nullptr;       // liquidLost         (liquid of wet pairs that vanished unruptured)
  LAMMPS_NS::FixPropertyAtom *events = nullptr;     // liquidBridgeEvents [formations, ruptures]: 1/2 per pair side, 1 per wall bridge
  LAMMPS_NS::FixPropertyAtom *exch = nullptr;       // liquidMigrationExchange (internal, ghost comm: PassSum columns)

private:
  void checkLost(const double *seen, bool stop_on_lost);
};

}  // namespace wetshear

#endif
