// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: the life cycle of particle-particle bridges (docs/model.md §3.1, §3.3): formation on
 * contact from the two films and rupture with redistribution to the neighbouring bridges, in the
 * deterministic two-pass form of docs/plugin.md ("The parallel two-pass rule").
 *
 *  pass 1, the pair loop: each evaluation records, for its owned atom i and for j only if j is
 *    owned too (then the pair is evaluated exactly once): surviving wet bridges (-> n_wet),
 *    ruptures (V_b set to 0, V_b/2 released per side) and formation candidates (dry touching
 *    pairs where a film exceeds V_min, -> n_form); nothing else changes;
 *  pass 2, endPass, after the pass sums reached the ghosts (liquid_exchange.h): the released
 *    liquid is shared out to the recorded surviving bridges, bridges are formed from the film
 *    snapshot, and the owned films are updated.  Every copy of a bridge computes its new V_b
 *    from identical numbers, so copies stay equal to the last bit.
 *
 * No LIGGGHTS calls (only its contact-flag bit): the per-particle arrays are passed in; the
 * model wires this to the contact hooks (cohesion_model_liquid_migration_inline.h). */
#ifndef WETSHEAR_BRIDGE_LIFE_CYCLE_H
#define WETSHEAR_BRIDGE_LIFE_CYCLE_H

#include "contact_model_constants.h"
#include "liquid_parameters.h"
#include "pass_sums.h"
#include <vector>

namespace wetshear {

class PairBridgeLifeCycle {
public:
  // true during the step's real force pass only (not LIGGGHTS' setup pass, not the extra pass
  // of compute pair/gran/local: docs/plugin.md, conservation pitfalls)
  bool active = false;

  // starts pass 1 on nlocal owned atoms
  void begin(int nlocal)
  {
    n_released = 0;
    seen.assign(nlocal, 0.);
    wet.clear();
    form.clear();
  }

  // pass 1: a wet bridge (volume Vb, history value *hist) that survives this evaluation
  void recordSurvivor(double *hist, int *flags, int i, int j, bool own_j, double Vb)
  {
    wet.push_back({hist, flags, i, j});  // n_wet counted from this list in countSurvivors
    seen[i] += 0.5 * Vb;
    if (own_j) seen[j] += 0.5 * Vb;
  }

  // pass 1: a dry touching pair in which either film exceeds V_min
  void recordFormationCandidate(double *hist, int *flags, int i, int j, bool own_j, double **sums)
  {
    form.push_back({hist, flags, i, j});
    sums[i][PASS_NFORM] += 1.;
    if (own_j) sums[j][PASS_NFORM] += 1.;
  }

  // pass 1: a wet bridge beyond its rupture distance; V_b is zeroed now (and the contact flag
  // that keeps its history cleared), half of it released to each side and shared out in
  // pass 2; events[p][1] counts ruptures (1/2 per side)
  void recordRupture(double *hist, int *flags, int i, int j, bool own_j, double Vb, double **sums, double **events)
  {
    n_released++;
    hist[0] = 0.;
    if (flags) *flags &= ~LIGGGHTS::ContactModels::CONTACT_COHESION_MODEL;
    sums[i][PASS_RELEASED] += 0.5 * Vb;
    seen[i] += 0.5 * Vb;
    events[i][EVENT_RUPTURED] += 0.5;
    if (own_j) { sums[j][PASS_RELEASED] += 0.5 * Vb; seen[j] += 0.5 * Vb; events[j][EVENT_RUPTURED] += 0.5; }
  }

  // this rank saw a rupture or a formation candidate in pass 1
  bool hasLocalEvents() const { return n_released > 0 || !form.empty(); }
  void clearEventCount() { n_released = 0; }

  // end of pass 1 on a step with events: n_wet of the owned atoms into sums (one per surviving
  // bridge, for i and for an owned j), before the sums go to the ghosts
  void countSurvivors(double **sums, int nlocal) const;

  // pass 2 (sums of owned atoms and ghosts complete): rupture redistribution (3.3), formation
  // (3.1) and the owned films; after it, heldNow() is the pair-bridge share of each owned atom
  void shareOutAndForm(const LiquidParameters &p, double **sums, double *film, double **events, int nlocal);

  // pair-bridge liquid accounted for by this step's evaluations (V_b/2 per side, before pass 2)
  const double *seenShares() const { return seen.data(); }
  // pair-bridge liquid held after pass 2
  const double *heldNow() const { return newshare.data(); }

private:
  struct BridgeRef { double *hist; int *flags; int i, j; };

  int n_released = 0;  // ruptures seen by this rank in the current pass
  std::vector<BridgeRef> wet, form;
  std::vector<double> seen, credit, debit, newshare;
};

}  // namespace wetshear

#endif
