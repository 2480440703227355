/* wetshear: implementation of the liquid/migration cohesion model (see the header and
 * docs/plugin.md).  Equation numbers refer to MODEL.md section 3.
 *
 * Conservation under domain decomposition (LIGGGHTS newton_pair off):
 *  - an owned/ghost pair is evaluated on both ranks, each with its own copy of V_b; a
 *    periodic pair twice on one rank.  Every evaluation changes per-particle sums only for
 *    its owned atom i, and for j only if j < nlocal (then the pair is evaluated once).
 *  - all changes of V_b are decided in endPass from data that is identical on every copy:
 *    the history value itself, the film snapshot forward-communicated in beginPass and the
 *    per-atom sums forward-communicated in endPass (liquid released by ruptures, number of
 *    surviving wet bridges, number of formation candidates).
 */
#include "cohesion_model_liquid_migration.h"
#include "dry_pair_compaction.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_property_atom.h"
#include "fix_property_global.h"
#include "fix_wall_gran.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_gran.h"
#include "update.h"
#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

using namespace LAMMPS_NS;

namespace LIGGGHTS {
namespace ContactModels {

namespace {
const char *CALLER = "cohesion model liquid/migration";
const char *EXCH = "liquidMigrationExchange";
using namespace liquid_migration_detail;
}

CohesionModel<COHESION_LIQUID_MIGRATION>::CohesionModel(LAMMPS *lmp, IContactHistorySetup *hsetup,
                                                        ContactModelBase *cmb)
    : CohesionModelBase(lmp, hsetup, cmb),
      history_offset(0), is_wall_model(cmb ? cmb->is_wall() : false),
      surfaceTension(0.), maxBridgeVolume(0.), minBridgeVolume(0.), chi(1.), ntab(0), stopOnLost(false), trimDryPairs(true),
      fix_film(0), fix_share(0), fix_pairshare(0), fix_wallshare(0), fix_lost(0), fix_events(0), fix_exch(0),
      pass_active(false), compacted_builds(-1), n_released(0)
{
  // bridge volume V_b (m^3); symmetric ("0"): both copies of a pair hold the same value
  history_offset = hsetup->add_history_value("liquidBridgeVolume", "0");
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::registerSettings(Settings &) {}

void CohesionModel<COHESION_LIQUID_MIGRATION>::postSettings(IContactHistorySetup *, ContactModelBase *)
{
  // create the per-atom properties when pair_style / fix wall/gran is parsed, so that
  // `set ... property/atom liquidFilmVolume` works and restart data is picked up
  createPerAtomProperties();
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::createPerAtomProperties()
{
  struct Spec { const char *name; const char *style; const char *restart; const char *ghost; int nval; };
  const Spec specs[] = {
      {"liquidFilmVolume", "scalar", "yes", "yes", 1},
      {"liquidBridgeShare", "scalar", "yes", "no", 1},
      {"liquidPairShare", "scalar", "yes", "no", 1},
      {"liquidWallBridge", "scalar", "yes", "no", 1},
      {"liquidLost", "scalar", "yes", "no", 1},
      {"liquidBridgeEvents", "vector", "yes", "no", 2},
      {EXCH, "vector", "no", "yes", X_N},
  };
  for (const Spec &s : specs) {
    if (modify->find_fix_property(s.name, "property/atom", s.style, 0, 0, CALLER, false)) continue;
    if (modify->find_fix(s.name) >= 0) {
      char msg[256];
      snprintf(msg, sizeof msg, "liquid/migration: fix ID %s exists but is not a fix property/atom %s %s",
               s.name, s.name, s.style);
      error->all(FLERR, msg);
    }
    std::vector<const char *> args = {s.name, "all", "property/atom", s.name, s.style, s.restart, s.ghost, "no"};
    for (int k = 0; k < s.nval; k++) args.push_back("0");
    modify->add_fix((int)args.size(), const_cast<char **>(args.data()));
  }
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::findPerAtomProperties()
{
  fix_film = static_cast<FixPropertyAtom *>(modify->find_fix_property("liquidFilmVolume", "property/atom", "scalar", 0, 0, CALLER));
  fix_share = static_cast<FixPropertyAtom *>(modify->find_fix_property("liquidBridgeShare", "property/atom", "scalar", 0, 0, CALLER));
  fix_pairshare = static_cast<FixPropertyAtom *>(modify->find_fix_property("liquidPairShare", "property/atom", "scalar", 0, 0, CALLER));
  fix_wallshare = static_cast<FixPropertyAtom *>(modify->find_fix_property("liquidWallBridge", "property/atom", "scalar", 0, 0, CALLER));
  fix_lost = static_cast<FixPropertyAtom *>(modify->find_fix_property("liquidLost", "property/atom", "scalar", 0, 0, CALLER));
  fix_events = static_cast<FixPropertyAtom *>(modify->find_fix_property("liquidBridgeEvents", "property/atom", "vector", 2, 0, CALLER));
  fix_exch = static_cast<FixPropertyAtom *>(modify->find_fix_property(EXCH, "property/atom", "vector", X_N, 0, CALLER));
  if (fix_film->comm_forward != 1)
    error->all(FLERR, "liquid/migration: fix liquidFilmVolume must communicate to ghosts "
               "(fix liquidFilmVolume all property/atom liquidFilmVolume scalar yes yes no 0)");
}

// ---------------------------------------------------------------- parameters

void CohesionModel<COHESION_LIQUID_MIGRATION>::readParameters()
{
  char msg[512];
  auto scalar = [&](const char *name, bool required, double dflt) -> double {
    Fix *f = modify->find_fix_property(name, "property/global", "scalar", 0, 0, CALLER, false);
    if (!f) {
      if (required) {
        snprintf(msg, sizeof msg, "liquid/migration: missing fix property/global %s (scalar)", name);
        error->all(FLERR, msg);
      }
      return dflt;
    }
    return static_cast<FixPropertyGlobal *>(f)->compute_scalar();
  };
  auto invalid = [&](const char *name, double v, const char *rule) {
    snprintf(msg, sizeof msg, "liquid/migration: invalid %s = %g (%s)", name, v, rule);
    error->all(FLERR, msg);
  };

  surfaceTension = scalar("surfaceTension", true, 0.);
  if (!(surfaceTension >= 0.)) invalid("surfaceTension", surfaceTension, "must be >= 0 N/m");
  maxBridgeVolume = scalar("maxBridgeVolume", true, 0.);
  if (!(maxBridgeVolume > 0.)) invalid("maxBridgeVolume", maxBridgeVolume, "must be > 0 m^3");
  minBridgeVolume = scalar("minBridgeVolume", false, 0.);
  if (!(minBridgeVolume >= 0. && minBridgeVolume < maxBridgeVolume))
    invalid("minBridgeVolume", minBridgeVolume, "must be >= 0 and < maxBridgeVolume");
  chi = scalar("distributionCoefficient", false, 1.);
  if (!(chi >= 0. && chi <= 1.)) invalid("distributionCoefficient", chi, "must be in [0, 1]");
  const double stop = scalar("stopOnLostLiquid", false, 0.);
  if (!(stop == 0. || stop == 1.)) invalid("stopOnLostLiquid", stop, "must be 0 or 1");
  stopOnLost = (stop == 1.);
  const double trim = scalar("trimDryPairs", false, 1.);
  if (!(trim == 0. || trim == 1.)) invalid("trimDryPairs", trim, "must be 0 or 1");
  trimDryPairs = (trim == 1.);

  const int ntypes = atom->ntypes;
  Fix *fa = modify->find_fix_property("contactAngle", "property/global", "peratomtype", 0, 0, CALLER, false);
  if (!fa) error->all(FLERR, "liquid/migration: missing fix property/global contactAngle (peratomtype, degrees)");
  FixPropertyGlobal *ca = static_cast<FixPropertyGlobal *>(
      modify->find_fix_property("contactAngle", "property/global", "peratomtype", ntypes, 0, CALLER));
  contactAngle.assign(ntypes + 1, 0.);
  for (int t = 1; t <= ntypes; t++) {
    const double deg = ca->compute_vector(t - 1);
    if (!(deg >= 0. && deg < 90.)) {
      snprintf(msg, sizeof msg, "liquid/migration: invalid contactAngle = %g for atom type %d (must be in [0, 90) degrees)", deg, t);
      error->all(FLERR, msg);
    }
    contactAngle[t] = deg * M_PI / 180.;
  }
}

double CohesionModel<COHESION_LIQUID_MIGRATION>::pairAngle(int itype, int jtype) const
{
  const int n = (int)contactAngle.size() - 1;
  const double ti = contactAngle[std::min(std::max(itype, 1), n)];
  const double tj = contactAngle[std::min(std::max(jtype, 1), n)];
  return 0.5 * (ti + tj);
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::tabulateAngles()
{
  // theta_ij = (theta_i + theta_j)/2 (radians); rupture factor 1 + theta/2; 2 pi gamma cos(theta)
  const int n = (int)contactAngle.size();
  ntab = n;
  ruptureFactor.assign(n * n, 1.);
  forceFactor.assign(n * n, 0.);
  for (int a = 1; a < n; a++)
    for (int b = 1; b < n; b++) {
      const double th = pairAngle(a, b);
      ruptureFactor[a * n + b] = 1. + 0.5 * th;
      forceFactor[a * n + b] = 2. * M_PI * surfaceTension * std::cos(th);
    }
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::connectToProperties(PropertyRegistry &registry)
{
  readParameters();
  tabulateAngles();
  createPerAtomProperties();
  findPerAtomProperties();

  // cut-off: the largest rupture distance s_c(V_max) (eq. 3.2) must stay inside the range
  // where LIGGGHTS calls surfacesClose: pairs s < (cdf-1)(r_i+r_j), walls gap < (cdf-1) r_i
  double rmin_local = std::numeric_limits<double>::max();
  for (int i = 0; i < atom->nlocal; i++) rmin_local = std::min(rmin_local, atom->radius[i]);
  double rmin = 0.;
  MPI_Allreduce(&rmin_local, &rmin, 1, MPI_DOUBLE, MPI_MIN, world);
  const double rreg = registry.min_radius();
  if (rreg > 0. && rreg < rmin) rmin = rreg;
  if (!(rmin > 0. && rmin < std::numeric_limits<double>::max()))
    error->all(FLERR, "liquid/migration: no particle radius known at init (create or insert particles before the first run)");
  double thetamax = 0.;
  for (size_t t = 1; t < contactAngle.size(); t++) thetamax = std::max(thetamax, contactAngle[t]);
  const double scmax = (1. + 0.5 * thetamax) * std::cbrt(maxBridgeVolume);
  const double reach = is_wall_model ? rmin : 2. * rmin;
  const double cdf = 1. + 1.1 * scmax / reach;
  if (is_wall_model) {
    // a primitive wall keeps its own particle list with the neighbour skin as threshold
    // (fix_wall_gran.cpp: buildNeighList(skin)), ignoring contact_distance_factor
    for (int k = 0; k < modify->nfix; k++) {
      if (strcmp(modify->fix[k]->style, "wall/gran") != 0) continue;
      FixWallGran *fw = dynamic_cast<FixWallGran *>(modify->fix[k]);
      if (fw && !fw->is_mesh_wall() && fw->contact_match("cohesion", "liquid/migration") &&
          neighbor->skin < 1.1 * scmax) {
        char msg[512];
        snprintf(msg, sizeof msg, "liquid/migration: primitive fix wall/gran %s only sees particles within the neighbor skin "
                 "(%g m); wall bridges rupture up to s_c(V_max) = %g m: use a neighbor skin >= %g m",
                 modify->fix[k]->id, neighbor->skin, scmax, 1.1 * scmax);
        error->all(FLERR, msg);
      }
    }
  }
  neighbor->register_contact_dist_factor(cdf);
  if (comm->me == 0) {
    char msg[256];
    snprintf(msg, sizeof msg, "liquid/migration (%s): s_c(V_max) = %g m, r_min = %g m -> contact_distance_factor >= %.6g (now %.6g)\n",
             is_wall_model ? "wall" : "pair", scmax, rmin, cdf, neighbor->contactDistanceFactor);
    if (screen) fputs(msg, screen);
    if (logfile) fputs(msg, logfile);
  }
}

// ---------------------------------------------------------------- forces

// ---------------------------------------------------------------- pass hooks (pairs)

void CohesionModel<COHESION_LIQUID_MIGRATION>::ensurePassBuffers()
{
  const int nlocal = atom->nlocal;
  seen.assign(nlocal, 0.);
  wet.clear();
  form.clear();
}

// Once per neighbour-list build, on the step of the build: drop the dry pairs that only the
// raised contact_distance_factor put into the list (dry_pair_compaction.cpp).
void CohesionModel<COHESION_LIQUID_MIGRATION>::compactPairList()
{
  if (!trimDryPairs || neighbor->ncalls == compacted_builds) return;
  compacted_builds = neighbor->ncalls;
  if (neighbor->ago != 0 || neighbor->lastcall != update->ntimestep) return;  // positions moved since
  PairGran *pg = dynamic_cast<PairGran *>(force->pair);
  if (!pg || !pg->list) return;  // e.g. pair_style hybrid: keep the full list
  wetshear::compact_dry_far_pairs(pg->list, atom->x, atom->radius, neighbor->skin, history_offset);
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::beginPass(SurfacesIntersectData &sidata, ForceData &, ForceData &)
{
  if (!is_wall_model) compactPairList();
  pass_active = sidata.computeflag && sidata.shearupdate;
  if (!pass_active) return;
  n_released = 0;
  ensurePassBuffers();
  // the films of the ghosts must be this step's (LIGGGHTS does not communicate fix
  // property/atom at borders, and owners changed films in the last endPass and wall fixes);
  // the per-atom sums of the pair loop start from zero for the owned atoms (ghost entries
  // are never added to: they are filled by the forward communication in endPass)
  fix_film->do_forward_comm();
  double **x = fix_exch->array_atom;
  const int nlocal = atom->nlocal;
  for (int p = 0; p < nlocal; p++) x[p][X_RELEASED] = x[p][X_NWET] = x[p][X_NFORM] = 0.;
}

void CohesionModel<COHESION_LIQUID_MIGRATION>::endPass(SurfacesIntersectData &, ForceData &, ForceData &)
{
  if (!pass_active) return;
  pass_active = false;
  const int nlocal = atom->nlocal;
  double *film = fix_film->vector_atom;
  double *share = fix_share->vector_atom;
  double *pairshare = fix_pairshare->vector_atom;
  double *wallshare = fix_wallshare->vector_atom;

  // quiet step (no rupture and no formation candidate on any rank): bridges, films and
  // shares are unchanged; only the lost-liquid check runs
  int events_local = (n_released > 0 || !form.empty()) ? 1 : 0, events = 0;
  MPI_Allreduce(&events_local, &events, 1, MPI_INT, MPI_MAX, world);
  n_released = 0;
  if (!events) {
    checkLost(nlocal, pairshare);
    for (int p = 0; p < nlocal; p++) {  // the evaluated bridges are all there is
      pairshare[p] = seen[p];
      share[p] = seen[p] + wallshare[p];
    }
    return;
  }

  // n_wet of the owned atoms: one per surviving wet bridge evaluated, counted for i and for an
  // owned j, as the pair loop counts released and n_form (only needed on steps with events)
  double **x = fix_exch->array_atom;
  for (const BridgeRef &b : wet) {
    x[b.i][X_NWET] += 1.;
    if (b.j < nlocal) x[b.j][X_NWET] += 1.;
  }
  fix_exch->do_forward_comm();  // released, n_wet, n_form of the ghosts (films: beginPass)

  credit.assign(nlocal, 0.);
  debit.assign(nlocal, 0.);
  newshare.assign(nlocal, 0.);

  // (3.3) feed the surviving wet bridges of each particle that released liquid:
  // each gets chi * released / n_wet; a bridge pushed past V_max keeps V_max and the
  // excess goes to the films of the feeding sides, in proportion to what each side fed
  for (const BridgeRef &b : wet) {
    const bool own_j = b.j < nlocal;
    const double ai = x[b.i][X_RELEASED] > 0. ? chi * x[b.i][X_RELEASED] / x[b.i][X_NWET] : 0.;
    const double aj = x[b.j][X_RELEASED] > 0. ? chi * x[b.j][X_RELEASED] / x[b.j][X_NWET] : 0.;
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
  for (int p = 0; p < nlocal; p++) {
    const double R = x[p][X_RELEASED];
    if (R > 0.) credit[p] += (x[p][X_NWET] > 0.) ? (1. - chi) * R : R;
  }

  // (3.1) formation on contact: each particle offers (V_f - V_min) / n_form to each of its
  // formation candidates of this step (dry touching pairs with V_f > V_min on either side;
  // n_form of a particle with film thus counts all its dry touching contacts); the bridge takes all of it up to V_max, beyond
  // that V_max with shares proportional to the offers
  for (const BridgeRef &b : form) {
    const bool own_j = b.j < nlocal;
    const double ci = std::max(film[b.i] - minBridgeVolume, 0.) / x[b.i][X_NFORM];
    const double cj = std::max(film[b.j] - minBridgeVolume, 0.) / x[b.j][X_NFORM];
    const double avail = ci + cj;
    if (!(avail > minBridgeVolume) || !(avail > 0.)) continue;
    double Vb, di, dj;
    if (avail <= maxBridgeVolume) { Vb = avail; di = ci; dj = cj; }
    else { Vb = maxBridgeVolume; const double f = maxBridgeVolume / avail; di = ci * f; dj = cj * f; }
    b.hist[0] = Vb;
    if (b.flags) *b.flags |= CONTACT_COHESION_MODEL;
    debit[b.i] += di;
    newshare[b.i] += 0.5 * Vb;
    fix_events->array_atom[b.i][0] += 0.5;
    if (own_j) { debit[b.j] += dj; newshare[b.j] += 0.5 * Vb; fix_events->array_atom[b.j][0] += 0.5; }
  }

  // apply to owned atoms, then the lost-liquid check against the shares held at the start
  for (int p = 0; p < nlocal; p++) film[p] += credit[p] - debit[p];
  checkLost(nlocal, pairshare);
  for (int p = 0; p < nlocal; p++) {
    pairshare[p] = newshare[p];
    share[p] = newshare[p] + wallshare[p];
  }
}

// Lost liquid = pair-bridge share held at the start of the step that no evaluated contact
// accounted for (a wet pair that left LIGGGHTS' evaluation range unruptured).
void CohesionModel<COHESION_LIQUID_MIGRATION>::checkLost(int nlocal, const double *pairshare)
{
  double *lost = fix_lost->vector_atom;
  int nlost = 0;
  for (int p = 0; p < nlocal; p++) {
    const double missing = pairshare[p] - seen[p];
    if (std::fabs(missing) > 1e-9 * std::max(pairshare[p], seen[p])) {
      lost[p] += missing;
      if (missing > 0.) nlost++;
    }
  }
  if (stopOnLost) {
    int nlost_all = 0;
    MPI_Allreduce(&nlost, &nlost_all, 1, MPI_INT, MPI_SUM, world);
    if (nlost_all > 0) {
      char msg[256];
      snprintf(msg, sizeof msg, "liquid/migration: %d particle(s) lost bridge liquid at step " BIGINT_FORMAT
               " (wet pair left the neighbour list before rupture; stopOnLostLiquid = 1)", nlost_all, update->ntimestep);
      error->all(FLERR, msg);
    }
  }
}

// ---------------------------------------------------------------- walls

// Particle-wall bridge (MODEL.md 3.1): forms on contact from the particle's film up to V_max,
// force with r = 2R (3.2), rupture at s_c; the wall holds no liquid, so the ruptured bridge
// returns to the particle's film.  Only the owned particle is involved: no communication.
void CohesionModel<COHESION_LIQUID_MIGRATION>::wallContact(SurfacesCloseData &scdata, bool touching,
                                                            const double en[3], ForceData &i_forces,
                                                            ForceData &j_forces)
{
  if (!scdata.contact_history) return;
  double *h = &scdata.contact_history[history_offset];
  const double Vb = h[0];
  const int i = scdata.i;
  const bool mutate = scdata.computeflag && scdata.shearupdate;
  const int ntype = (int)contactAngle.size() - 1;
  const int tt = std::min(std::max(scdata.itype, 1), ntype) * ntab + std::min(std::max(scdata.jtype, 1), ntype);
  const double reff = 2. * scdata.radi;
  const double F0 = reff * forceFactor[tt];
  if (touching) {
    if (Vb > 0.) {
      applyForce(F0, en, scdata.area_ratio, true, i_forces, j_forces);
    } else if (mutate) {
      double *film = fix_film->vector_atom;
      const double avail = film[i] - minBridgeVolume;
      if (avail > minBridgeVolume && avail > 0.) {
        const double V = std::min(avail, maxBridgeVolume);
        h[0] = V;
        film[i] -= V;
        fix_wallshare->vector_atom[i] += V;
        fix_share->vector_atom[i] += V;
        fix_events->array_atom[i][0] += 1.;
      }
    }
    return;
  }
  if (!(Vb > 0.)) return;
  const double s = std::sqrt(scdata.rsq) - scdata.radi;
  const double sc = ruptureFactor[tt] * std::cbrt(Vb);
  if (s > sc) {
    if (mutate) {
      h[0] = 0.;
      fix_film->vector_atom[i] += Vb;
      fix_wallshare->vector_atom[i] -= Vb;
      fix_share->vector_atom[i] -= Vb;
      fix_events->array_atom[i][1] += 1.;
    }
    return;
  }
  applyForce(liquid_migration_willett(F0, s, reff, Vb), en, scdata.area_ratio, true, i_forces, j_forces);
  scdata.has_force_update = true;
}

}  // namespace ContactModels
}  // namespace LIGGGHTS
