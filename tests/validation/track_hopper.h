/* track_hopper.h: synthetic hopper2d references for the tracking tests and benchmark.
 *
 * hopper_trial() makes a DataTrial on the bundled planar model without files: every coordinate
 * at its default except a knee-bend "bounce" in contact, theta(t) = bounce (1 - cos(2 pi t/T))/2
 * with hip = theta, knee = 2 theta, ankle = theta (thigh and shank equally inclined: the foot
 * stays flat), the pelvis moved so that the ankle centre stays where it is in the default pose,
 * lowered by sink (m, the spheres' penetration under load). GRF of the right foot
 * (ground_force_v*, N): vertical m (g + y_pelvis'') - S, horizontal 0; a support force S =
 * support_bw BW (column support_force, N) when support_bw > 0. Pipeline "none": the references
 * are not-a-knot cubic B-splines of the samples. bounce = 0: standing still. */
#ifndef TRACK_HOPPER_H
#define TRACK_HOPPER_H

#include <math.h>
#include <string.h>

#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"

static void hopper_trial_free(DataTrial *t) {
  data_reference_free(t->angles);
  data_reference_free(t->grf);
  data_reference_free(t->support);
  memset(t, 0, sizeof *t);
}

static int hopper_trial(const OsimModel *m, double T, int nrows, double bounce, double sink, double support_bw,
                        DataTrial *tr) {
  memset(tr, 0, sizeof *tr);
  int n = m->ncoords, hip = osim_find_coord(m, "hip_flexion_r"), knee = osim_find_coord(m, "knee_angle_r");
  int ankle = osim_find_coord(m, "ankle_angle_r"), tx = osim_find_coord(m, "pelvis_tx"), ty = osim_find_coord(m, "pelvis_ty");
  int calcn = osim_find_body(m, "calcn_r");
  if (hip < 0 || knee < 0 || ankle < 0 || tx < 0 || ty < 0 || calcn < 0 || n > 64 || nrows < 4) return -1;
  double mass = osim_total_mass(m), bw = 9.81 * mass;
  tr->name = "hopper_synthetic";
  tr->body_weight = bw;
  const char *names[64], *units[64];
  for (int c = 0; c < n; c++)
    names[c] = m->coords[c].name, units[c] = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
  DataTable *kin = data_table_new((size_t)nrows, (size_t)n, names, units);
  const char *gn[3] = {"ground_force_vx", "ground_force_vy", "ground_force_vz"}, *gu[3] = {"N", "N", "N"};
  DataTable *grf = data_table_new((size_t)nrows, 3, gn, gu);
  const char *sn[1] = {"support_force"};
  DataTable *sup = data_table_new((size_t)nrows, 1, sn, gu);
  ModelTree *tree = NULL;
  HlError me;
  SxFunc *st = NULL;
  double zero3[3] = {0, 0, 0};
  int rc = -1;
  if (!kin || !grf || !sup || model_tree_new(m, &tree, &me)) goto out;
  if (!(st = model_station_func_new(tree, 1, &calcn, zero3, &me))) goto out;
  double w[4096], q[64] = {0}, qd[64] = {0}, pos[3], vel[3], acc[3], p0[3];
  if (sx_func_work(st) > 4096) goto out;
  for (int c = 0; c < n; c++) q[c] = m->coords[c].default_value;
  const double *in[3];
  in[sx_func_in_index(st, "q")] = q, in[sx_func_in_index(st, "qd")] = qd, in[sx_func_in_index(st, "qdd")] = qd;
  double *o[3];
  o[sx_func_out_index(st, "pos")] = pos, o[sx_func_out_index(st, "vel")] = vel, o[sx_func_out_index(st, "acc")] = acc;
  sx_func_eval(st, in, o, w);
  memcpy(p0, pos, sizeof p0);
  for (int i = 0; i < nrows; i++) {
    double t = T * i / (nrows - 1), th = bounce * (1 - cos(2 * M_PI * t / T)) / 2;
    for (int c = 0; c < n; c++) q[c] = m->coords[c].default_value;
    q[hip] = th, q[knee] = 2 * th, q[ankle] = th;
    sx_func_eval(st, in, o, w);
    q[tx] -= pos[0] - p0[0];
    q[ty] -= pos[1] - p0[1] + sink;
    kin->time[i] = grf->time[i] = sup->time[i] = t;
    for (int c = 0; c < n; c++) data_table_col(kin, (size_t)c)[i] = q[c];
  }
  /* vertical GRF from the pelvis height's second difference (periodic ends) */
  double h = T / (nrows - 1), S = support_bw * bw;
  double *fy = data_table_col(grf, 1), *y = data_table_col(kin, (size_t)ty);
  for (int i = 0; i < nrows; i++) {
    int a = i == 0 ? nrows - 2 : i - 1, b = i == nrows - 1 ? 1 : i + 1;
    fy[i] = mass * (9.81 + (y[a] - 2 * y[i] + y[b]) / (h * h)) - S;
    data_table_col(grf, 0)[i] = data_table_col(grf, 2)[i] = 0;
    data_table_col(sup, 0)[i] = S;
  }
  DataPipeline pipe;
  HlError de;
  data_pipeline_named("none", &pipe);
  pipe.normalise_forces = 0;
  if (data_reference_build(kin, NULL, 0, DATA_ROLE_KINEMATICS, &pipe, bw, &tr->angles, &de) ||
      data_reference_build(grf, NULL, 0, DATA_ROLE_FORCES, &pipe, bw, &tr->grf, &de) ||
      (support_bw > 0 && data_reference_build(sup, NULL, 0, DATA_ROLE_FORCES, &pipe, bw, &tr->support, &de)))
    goto out;
  rc = 0;
out:
  sx_func_free(st);
  model_tree_free(tree);
  data_table_free(kin);
  data_table_free(grf);
  data_table_free(sup);
  if (rc) hopper_trial_free(tr);
  return rc;
}

#endif
