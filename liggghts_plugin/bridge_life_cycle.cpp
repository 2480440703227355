// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: pass 2 of the particle-particle bridge life cycle (see the header): rupture
 * redistribution (docs/model.md §3.3) and formation on contact (§3.1).  Equation numbers: docs/model.md §3. */
#include "bridge_life_cycle.h"

#include <algorithm>

namespace wetshear {

void PairBridgeLifeCycle::countSurvivors(double **sums, int nlocal) const
{
  for (const BridgeRef &b : wet) {
    sums[b.i][PASS_NWET] += 1.;
    if (b.j < nlocal) sums[b.j][PASS_NWET] += 1.;
  }
}

void PairBridgeLifeCycle::shareOutAndForm(const LiquidParameters &p, double **x, double *film,
                                          double **events, int nlocal)
{
  const double chi = p.chi, maxBridgeVolume = p.maxBridgeVolume, minBridgeVolume = p.minBridgeVolume;
  credit.assign(nlocal, 0.);
  debit.assign(nlocal, 0.);
  newshare.assign(nlocal, 0.);

  // (3.3) a rupture released V_b/2 on each side, whatever the two radii; feed the surviving
  // wet bridges of each particle that released liquid: each gets chi * released / n_wet; a
  // bridge pushed past V_max keeps V_max and the excess goes to the films of the feeding
  // sides, in proportion to what each side fed
  for (const BridgeRef &b : wet) {
    const bool own_j = b.j < nlocal;
    const double ai = x[b.i][PASS_RELEASED] > 0. ? chi * x[b.i][PASS_RELEASED] / x[b.i][PASS_NWET] : 0.;
    const double aj = x[b.j][PASS_RELEASED] > 0. ? chi * x[b.j][PASS_RELEASED] / x[b.j][PASS_NWET] : 0.;
    double Vb = b.hist[0] + ai + aj;
    if (Vb > maxBridgeVolume && ai + aj > 0.) {
      const double excess = Vb - maxBridgeVolume;
      const double ei = excess * (ai / (ai + aj));
      credit[b.i] += ei;
      if (own_j) credit[b.j] += excess - ei;
      Vb = maxBridgeVolume;
    }
    b.hist[0] = Vb;
    newshare[b.i] += 0.5 * Vb;
    if (own_j) newshare[b.j] += 0.5 * Vb;
  }
  // released liquid not given to bridges: all of it without wet neighbours, else (1 - chi)
  for (int q = 0; q < nlocal; q++) {
    const double R = x[q][PASS_RELEASED];
    if (R > 0.) credit[q] += (x[q][PASS_NWET] > 0.) ? (1. - chi) * R : R;
  }

  // (3.1) formation on contact: each particle offers (V_f - V_min) / n_form to each of its
  // formation candidates of this step (dry touching pairs with V_f > V_min on either side, so
  // n_form of a particle with film counts all its dry touching contacts); the bridge takes all
  // of it up to V_max, beyond that V_max with shares proportional to the offers; the offers
  // depend on the films only, not on the radii (docs/model.md §3.1)
  for (const BridgeRef &b : form) {
    const bool own_j = b.j < nlocal;
    const double ci = std::max(film[b.i] - minBridgeVolume, 0.) / x[b.i][PASS_NFORM];
    const double cj = std::max(film[b.j] - minBridgeVolume, 0.) / x[b.j][PASS_NFORM];
    const double avail = ci + cj;
    if (!(avail > minBridgeVolume) || !(avail > 0.)) continue;
    double Vb, di, dj;
    if (avail <= maxBridgeVolume) { Vb = avail; di = ci; dj = cj; }
    else { Vb = maxBridgeVolume; const double f = maxBridgeVolume / avail; di = ci * f; dj = cj * f; }
    b.hist[0] = Vb;
    if (b.flags) *b.flags |= LIGGGHTS::ContactModels::CONTACT_COHESION_MODEL;
    debit[b.i] += di;
    newshare[b.i] += 0.5 * Vb;
    events[b.i][EVENT_FORMED] += 0.5;
    if (own_j) { debit[b.j] += dj; newshare[b.j] += 0.5 * Vb; events[b.j][EVENT_FORMED] += 0.5; }
  }

  // the owned films
  for (int q = 0; q < nlocal; q++) film[q] += credit[q] - debit[q];
}

}  // namespace wetshear
