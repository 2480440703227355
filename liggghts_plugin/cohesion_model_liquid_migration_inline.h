/* wetshear: inline hot-path members of the liquid/migration cohesion model (pair loop),
 * included by cohesion_model_liquid_migration.h so LIGGGHTS' compute_force inlines them.
 * Equation numbers refer to MODEL.md section 3; see cohesion_model_liquid_migration.cpp. */
#ifndef WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_INLINE_H
#define WETSHEAR_COHESION_MODEL_LIQUID_MIGRATION_INLINE_H

#include "atom.h"
#include "fix_property_atom.h"
#include <cmath>

namespace LIGGGHTS {
namespace ContactModels {

namespace liquid_migration_detail {
enum { X_RELEASED = 0, X_NWET = 1, X_NFORM = 2, X_N = 3 };
}

inline void CohesionModel<COHESION_LIQUID_MIGRATION>::applyForce(double F, const double en[3], double area_ratio,
                                                          bool is_wall, ForceData &i_forces,
                                                          ForceData &j_forces) const
{
  // attractive: pulls i towards j (en points from j to i)
  const double fx = -F * en[0], fy = -F * en[1], fz = -F * en[2];
  if (is_wall) {
    i_forces.delta_F[0] += fx * area_ratio;
    i_forces.delta_F[1] += fy * area_ratio;
    i_forces.delta_F[2] += fz * area_ratio;
  } else {
    i_forces.delta_F[0] += fx;
    i_forces.delta_F[1] += fy;
    i_forces.delta_F[2] += fz;
    j_forces.delta_F[0] -= fx;
    j_forces.delta_F[1] -= fy;
    j_forces.delta_F[2] -= fz;
  }
}

// Willett et al. (2000), simplified (MODEL.md 3.2): F0 / (1 + 1.05 s^ + 2.5 s^^2), s^ = s sqrt(r/V_b)
inline double liquid_migration_willett(double F0, double s, double reff, double Vb)
{
  if (s <= 0.) return F0;
  const double sh = s * std::sqrt(reff / Vb);
  return F0 / (1. + 1.05 * sh + 2.5 * sh * sh);
}

// always_inline: called for every touching pair; as an out-of-line call its register saves
// and restores cost about a third of its work (cachegrind)
inline __attribute__((always_inline)) void CohesionModel<COHESION_LIQUID_MIGRATION>::surfacesIntersect(SurfacesIntersectData &sidata,
                                                                  ForceData &i_forces, ForceData &j_forces)
{
  if (sidata.is_wall) { wallContact(sidata, true, sidata.en, i_forces, j_forces); return; }

  double *h = &sidata.contact_history[history_offset];
  const double Vb = h[0];
  const int i = sidata.i, j = sidata.j;
  const bool own_j = j < atom->nlocal;
  if (Vb > 0.) {
    // touching and wet: constant force 2 pi r gamma cos(theta), r = 2 R1 R2/(R1+R2) (3.2)
    const double reff = 2. * sidata.radi * sidata.radj / (sidata.radi + sidata.radj);
    const double F0 = reff * forceFactor[sidata.itype * ntab + sidata.jtype];
    applyForce(F0, sidata.en, 1., false, i_forces, j_forces);
    if (sidata.contact_flags) *sidata.contact_flags |= CONTACT_COHESION_MODEL;
    if (pass_active) {
      wet.push_back({h, sidata.contact_flags, i, j});  // n_wet counted from this list in endPass
      seen[i] += 0.5 * Vb;
      if (own_j) seen[j] += 0.5 * Vb;
    }
  } else if (pass_active) {
    // dry contact: candidate for formation (3.1) if either film can give, decided in endPass
    // films of owned atoms and of ghosts (forward-communicated in beginPass): the same
    // snapshot on every copy of the pair; they change only in endPass and the wall fixes
    const double *film = fix_film->vector_atom;
    if (film[i] > minBridgeVolume || film[j] > minBridgeVolume) {
      double **x = fix_exch->array_atom;
      form.push_back({h, sidata.contact_flags, i, j});
      x[i][liquid_migration_detail::X_NFORM] += 1.;
      if (own_j) x[j][liquid_migration_detail::X_NFORM] += 1.;
    }
  }
}

// Called for every pair within the contact_distance_factor range that does not touch: dry
// pairs (the common case) return here, inlined into the pair loop without a call
inline __attribute__((always_inline)) void CohesionModel<COHESION_LIQUID_MIGRATION>::surfacesClose(
    SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces)
{
  if (!scdata.contact_history) return;
  const double Vb = scdata.contact_history[history_offset];
  if (!(Vb > 0.)) return;  // dry and separated: nothing
  wetSurfacesClose(scdata, Vb, i_forces, j_forces);
}

inline __attribute__((noinline)) void CohesionModel<COHESION_LIQUID_MIGRATION>::wetSurfacesClose(
    SurfacesCloseData &scdata, const double Vb, ForceData &i_forces, ForceData &j_forces)
{
  double *h = &scdata.contact_history[history_offset];
  const double r = std::sqrt(scdata.rsq);
  const double dn = std::sqrt(scdata.delta[0] * scdata.delta[0] + scdata.delta[1] * scdata.delta[1] +
                              scdata.delta[2] * scdata.delta[2]);
  const double en[3] = {scdata.delta[0] / dn, scdata.delta[1] / dn, scdata.delta[2] / dn};
  if (scdata.is_wall) { wallContact(scdata, false, en, i_forces, j_forces); return; }
  const int i = scdata.i, j = scdata.j;
  const bool own_j = j < atom->nlocal;
  const int tt = scdata.itype * ntab + scdata.jtype;
  const double s = r - scdata.radsum;
  const double sc = ruptureFactor[tt] * std::cbrt(Vb);  // rupture distance (3.2, Lian et al.)
  if (s > sc) {
    // rupture: half to each side, shared out in endPass (3.3)
    if (pass_active) {
      n_released++;
      h[0] = 0.;
      if (scdata.contact_flags) *scdata.contact_flags &= ~CONTACT_COHESION_MODEL;
      double **x = fix_exch->array_atom;
      x[i][liquid_migration_detail::X_RELEASED] += 0.5 * Vb;
      seen[i] += 0.5 * Vb;
      fix_events->array_atom[i][1] += 0.5;
      if (own_j) { x[j][liquid_migration_detail::X_RELEASED] += 0.5 * Vb; seen[j] += 0.5 * Vb; fix_events->array_atom[j][1] += 0.5; }
    }
    return;
  }
  const double reff = 2. * scdata.radi * scdata.radj / scdata.radsum;
  const double F0 = reff * forceFactor[tt];
  applyForce(liquid_migration_willett(F0, s, reff, Vb), en, 1., false, i_forces, j_forces);
  scdata.has_force_update = true;
  if (scdata.contact_flags) *scdata.contact_flags |= CONTACT_COHESION_MODEL;
  if (pass_active) {
    wet.push_back({h, scdata.contact_flags, i, j});  // n_wet counted from this list in endPass
    seen[i] += 0.5 * Vb;
    if (own_j) seen[j] += 0.5 * Vb;
  }
}

}  // namespace ContactModels
}  // namespace LIGGGHTS

#endif
