/* wetshear: the pair loop (PairStyles::Granular<...>::compute_force) of the pair styles that use
 * the liquid/migration cohesion model.
 *
 * A copy of LIGGGHTS 3.8's loop (pair_gran_base.h) with one change of order, no change of
 * result: a neighbour beyond the surfacesClose range (rsq >= (contact_distance_factor *
 * radsum)^2) is skipped right after its distance is known, before the loop fills the contact
 * data, resets the force buffers and loads types and velocities for it.  Such a pair gets no
 * model call and no force in the original loop either.  The model's contact_distance_factor
 * (> 1.27 for V_max = 8e-11 m^3 and 2 mm particles) makes such neighbours common: the
 * neighbour list reaches radsum * factor + skin.  The early skip is only taken when nothing
 * else happens per pair (no multicontact radius growth, no insert/stream/predefined history
 * copy); otherwise the loop runs the original order.
 */
#ifndef WETSHEAR_PAIR_LOOP_LIQUID_MIGRATION_H
#define WETSHEAR_PAIR_LOOP_LIQUID_MIGRATION_H

#include "pair_gran_base.h"

namespace LIGGGHTS {
namespace PairStyles {

template <typename CModel>
void liquid_migration_pair_loop(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::PairGran *pg, CModel &cmodel,
                                ContactModels::SurfacesIntersectData *aligned_sidata,
                                ContactModels::ForceData *aligned_i_forces,
                                ContactModels::ForceData *aligned_j_forces, int eflag, int vflag, int addflag)
{
  using namespace LAMMPS_NS;
  using namespace ContactModels;
  Atom *atom = lmp->atom;
  Modify *modify = lmp->modify;
  Neighbor *neighbor = lmp->neighbor;
  Update *update = lmp->update;

  if (eflag || vflag)
    pg->ev_setup(eflag, vflag);
  else
    pg->evflag = pg->vflag_fdotr = 0;

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  double *mass = atom->mass;
  int *type = atom->type;
  int *mask = atom->mask;
  int *tag = atom->tag;
  int nlocal = atom->nlocal;
  const int newton_pair = lmp->force->newton_pair;

  int inum = pg->list->inum;
  int *ilist = pg->list->ilist;
  int *numneigh = pg->list->numneigh;

  int **firstneigh = pg->list->firstneigh;
  int **first_contact_flag = pg->listgranhistory ? pg->listgranhistory->firstneigh : NULL;
  double **first_contact_hist = pg->listgranhistory ? pg->listgranhistory->firstdouble : NULL;

  const int dnum = pg->dnum();
  const bool store_contact_forces = pg->storeContactForces();
  const bool store_contact_forces_stress = pg->storeContactForcesStress();
  const int freeze_group_bit = pg->freeze_group_bit();

  const double contactDistanceMultiplier = neighbor->contactDistanceFactor * neighbor->contactDistanceFactor;

  std::vector<FixInsertStreamPredefined *> fix_insert;
  int nfix_insert = modify->n_fixes_style("insert/stream/predefined");
  for (int i = 0; i < nfix_insert; i++) {
    FixInsertStreamPredefined *fix =
        static_cast<FixInsertStreamPredefined *>(modify->find_fix_style("insert/stream/predefined", i));
    if (fix->has_inserted()) fix_insert.push_back(fix);
  }

  // wetshear: the early skip of out-of-range neighbours is exact only when the loop does
  // nothing else per pair (see the file comment)
  const bool sum_delta = pg->storeSumDelta();
  const bool early_skip = !sum_delta && fix_insert.empty();
  const bool close_allowed = !atom->shapetype_flag;

  memset(aligned_sidata, 0, sizeof(SurfacesIntersectData));
  memset(aligned_i_forces, 0, sizeof(ForceData));
  memset(aligned_j_forces, 0, sizeof(ForceData));
  aligned_sidata->area_ratio = 1.0;

  SurfacesIntersectData &sidata = *aligned_sidata;
  ForceData &i_forces = *aligned_i_forces;
  ForceData &j_forces = *aligned_j_forces;
  sidata.is_wall = false;
  sidata.computeflag = pg->computeflag();
  sidata.shearupdate = pg->shearupdate();

  cmodel.beginPass(sidata, i_forces, j_forces);

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0];
    const double ytmp = x[i][1];
    const double ztmp = x[i][2];
    double radi = radius[i];
    int *const contact_flags = first_contact_flag ? first_contact_flag[i] : NULL;
    double *const all_contact_hist = first_contact_hist ? first_contact_hist[i] : NULL;
    int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];

    sidata.i = i;
    sidata.radi = radi;

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;

      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      double radj = radius[j];

      // wetshear: out of range of both surfacesIntersect and surfacesClose -> nothing to do
      if (early_skip) {
        const double rs = radi + radj;
        if (rsq >= contactDistanceMultiplier * rs * rs && rsq >= rs * rs) continue;
      }

      if (sum_delta) {
        FixContactPropertyAtom *mcFix = pg->fix_store_multicontact_delta();
        const int cj = mcFix->has_partner(i, tag[j]);
        radi = radius[i];
        if (cj != -1) {
          const double *const dataI = mcFix->contacthistory(i, cj);
          radi += dataI[3];
        }
        const int ci = mcFix->has_partner(j, tag[i]);
        if (ci != -1) {
          const double *const dataJ = mcFix->contacthistory(j, ci);
          radj += dataJ[3];
        }
      }

      sidata.radj = radj;
      const double radsum = radi + radj;

      sidata.j = j;
      sidata.delta[0] = delx;
      sidata.delta[1] = dely;
      sidata.delta[2] = delz;
      sidata.rsq = rsq;
      sidata.radsum = radsum;
      sidata.contact_flags = contact_flags ? &contact_flags[jj] : NULL;
      sidata.contact_history = all_contact_hist ? &all_contact_hist[dnum * jj] : NULL;

      if (!fix_insert.empty()) {
        std::vector<FixInsertStreamPredefined *>::iterator it = fix_insert.begin();
        for (; it != fix_insert.end(); it++) (*it)->copy_history(i, j, sidata.contact_history);
      }

      i_forces.reset();
      j_forces.reset();

      sidata.v_i = v[i];
      sidata.v_j = v[j];
      const int itype = type[i];
      const int jtype = type[j];
      sidata.itype = itype;
      sidata.jtype = jtype;

      if (rsq < radsum * radsum && cmodel.checkSurfaceIntersect(sidata)) {
        const double r = sqrt(rsq);
        const double rinv = 1.0 / r;

        const double enx_sphere = delx * rinv;
        const double eny_sphere = dely * rinv;
        const double enz_sphere = delz * rinv;

        double mi, mj;
        if (rmass) {
          mi = rmass[i];
          mj = rmass[j];
        } else {
          mi = mass[itype];
          mj = mass[jtype];
        }
        if (pg->fr_pair()) {
          const double *mass_rigid = pg->mr_pair();
          if (mass_rigid[i] > 0.0) mi = mass_rigid[i];
          if (mass_rigid[j] > 0.0) mj = mass_rigid[j];
        }

        double meff = mi * mj / (mi + mj);
        if (mask[i] & freeze_group_bit) meff = mj;
        if (mask[j] & freeze_group_bit) meff = mi;

        sidata.r = r;
        sidata.rinv = rinv;
        sidata.meff = meff;
        sidata.mi = mi;
        sidata.mj = mj;

        if (atom->sphere_flag) {
          sidata.en[0] = enx_sphere;
          sidata.en[1] = eny_sphere;
          sidata.en[2] = enz_sphere;
        }
        sidata.omega_i = omega[i];
        sidata.omega_j = omega[j];

        cmodel.surfacesIntersect(sidata, i_forces, j_forces);
        cmodel.endSurfacesIntersect(sidata, 0, i_forces, j_forces);
        sidata.has_force_update = true;
      } else if (rsq < contactDistanceMultiplier * radsum * radsum && close_allowed) {
        sidata.has_force_update = false;
        cmodel.surfacesClose(sidata, i_forces, j_forces);
      } else
        sidata.has_force_update = false;

      if (sidata.has_force_update) {
        if (sidata.computeflag) {
          const double relax_i = pg->relax(i);
          double *const fi = f[i], *const ti = torque[i];
          for (int c = 0; c < 3; c++) {
            fi[c] += relax_i * i_forces.delta_F[c];
            ti[c] += relax_i * i_forces.delta_torque[c];
          }
          if (newton_pair || j < nlocal) {
            const double relax_j = pg->relax(j);
            double *const fj = f[j], *const tj = torque[j];
            for (int c = 0; c < 3; c++) {
              fj[c] += relax_j * j_forces.delta_F[c];
              tj[c] += relax_j * j_forces.delta_torque[c];
            }
          }
          if (pg->store_sum_normal_force()) {
            double *const iforce = pg->get_sum_normal_force_ptr(i);
            const double fDotN = vectorDot3D(i_forces.delta_F, sidata.en);
            *iforce += fDotN;
            if (j < nlocal || newton_pair) {
              double *const jforce = pg->get_sum_normal_force_ptr(j);
              *jforce += fDotN;
            }
          }
        }

        if (pg->cpl() && addflag) pg->cpl_add_pair(sidata, i_forces);

        if (pg->evflag)
          pg->ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, i_forces.delta_F[0], i_forces.delta_F[1],
                           i_forces.delta_F[2], sidata.delta[0], sidata.delta[1], sidata.delta[2]);

        if (store_contact_forces && 0 == update->ntimestep % pg->storeContactForcesEvery()) {
          double forces_torques_i[6], forces_torques_j[6];
          if (pg->fix_contact_forces()->has_partner(i, atom->tag[j]) == -1) {
            vectorCopy3D(i_forces.delta_F, &(forces_torques_i[0]));
            vectorCopy3D(i_forces.delta_torque, &(forces_torques_i[3]));
            pg->fix_contact_forces()->add_partner(i, atom->tag[j], forces_torques_i);
          }
          if (pg->fix_contact_forces()->has_partner(j, atom->tag[i]) == -1) {
            vectorCopy3D(j_forces.delta_F, &(forces_torques_j[0]));
            vectorCopy3D(j_forces.delta_torque, &(forces_torques_j[3]));
            pg->fix_contact_forces()->add_partner(j, atom->tag[i], forces_torques_j);
          }
        }

        if (store_contact_forces_stress) {
          double forces_pos[4];
          if (pg->fix_contact_forces_stress()->has_partner(i, atom->tag[j]) == -1) {
            vectorCopy3D(i_forces.delta_F, &(forces_pos[0]));
            forces_pos[3] = (double)j;
            pg->fix_contact_forces_stress()->add_partner(i, atom->tag[j], forces_pos);
          }
          if (pg->fix_contact_forces_stress()->has_partner(j, atom->tag[i]) == -1) {
            vectorCopy3D(j_forces.delta_F, &(forces_pos[0]));
            forces_pos[3] = (double)i;
            pg->fix_contact_forces_stress()->add_partner(j, atom->tag[i], forces_pos);
          }
        }
      }
    }
  }

  cmodel.endPass(sidata, i_forces, j_forces);

  if (pg->cpl() && addflag) pg->cpl_pair_finalize();

  if (store_contact_forces) pg->fix_contact_forces()->do_forward_comm();
  if (store_contact_forces_stress) pg->fix_contact_forces_stress()->do_forward_comm();
}

}  // namespace PairStyles
}  // namespace LIGGGHTS

#endif
