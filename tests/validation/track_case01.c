/* track_case01.c: tracks the walking trial of oracle case 01 (gait10dof18musc) and prints the
 * figures of docs/VALIDATION.md "Tracking". Usage (from the project root):
 *   track_case01 [T0 T1 N [GUESSES [CODEGEN [MUSCLES]]]]   window in s (0 0 = the crop window);
 * GUESSES 1 data-informed, 2 zero, 3 both; MUSCLES 1 adds the 18 muscles (surrogates fitted on
 * 2000 poses), 0 leaves the legs torque-driven. Environment: TRACK_PRINT (IPOPT print level),
 * TRACK_MAXITER, TRACK_SMOOTH (TrackSpec.fn_smooth, rad; 0 = OpenSim's splines exactly). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/track.h"

#define CASE "../shared/oracle/01_gait10dof18musc_walk/"

int main(int argc, char **argv) {
  double t0 = argc > 2 ? atof(argv[1]) : 0, t1 = argc > 2 ? atof(argv[2]) : 0;
  int N = argc > 3 ? atoi(argv[3]) : 50, guesses = argc > 4 ? atoi(argv[4]) : 3;
  int codegen = argc > 5 ? atoi(argv[5]) : 1, muscles = argc > 6 ? atoi(argv[6]) : 1;
  OsimModel *m = NULL;
  HlError oe;
  if (osim_read_file(CASE "model/subject01.osim", &m, &oe)) {
    fprintf(stderr, "%s\n", oe.msg);
    return 1;
  }
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.name = "subject01_walk";
  ds.kinematics = CASE "reference/IK/subject01_walk_IK.mot";
  ds.grf = CASE "input/subject01_walk_grf.mot";
  ds.moments = CASE "reference/ID/subject01_walk_ID.sto";
  ds.body_mass = osim_total_mass(m);
  DataTrial *tr = NULL;
  HlError de;
  if (data_trial_load(&ds, &tr, &de)) {
    fprintf(stderr, "%s\n", de.msg);
    return 1;
  }
  char buf[512];
  data_trial_summary_format(tr, buf, sizeof buf);
  printf("%s\n", buf);
  TrackSpec s;
  HlError err = {0};
  if (track_spec_defaults(&s, m, tr, &err)) {
    fprintf(stderr, "%s\n", err.msg);
    return 1;
  }
  if (t1 > t0) s.t0 = t0, s.t1 = t1;
  if (muscles && track_spec_add_muscles(&s, 2000, &err)) {
    fprintf(stderr, "%s\n", err.msg);
    return 1;
  }
  printf("muscles: %d", s.muscles.n);
  for (int j = 0; j < s.muscles.n; j++) printf(" %s(P_V %.2f, %d dof, order %d)", m->muscles[s.muscles.index[j]].name, s.muscles.effort_w[j], s.muscles.sur[j].n_dof, s.muscles.sur[j].fit.order);
  printf("\n");
  s.solver.N = N, s.solver.guesses = guesses, s.solver.codegen = codegen;
  s.solver.print_level = getenv("TRACK_PRINT") ? atoi(getenv("TRACK_PRINT")) : 0;
  if (getenv("TRACK_MAXITER")) s.solver.max_iter = atoi(getenv("TRACK_MAXITER"));
  if (getenv("TRACK_SMOOTH")) s.fn_smooth = atof(getenv("TRACK_SMOOTH")); /* knot smoothing, rad */
  printf("window [%.3f, %.3f] s, N = %d, degree %d, roles:", s.t0, s.t1, s.solver.N, s.solver.degree);
  for (int c = 0; c < m->ncoords; c++) printf(" %s=%d", m->coords[c].name, s.role[c]);
  printf("\n");
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc < 0) {
    fprintf(stderr, "%s\n", err.msg);
    return 3;
  }
  printf("%s\n", r.message);
  printf("build %.2f s\n", r.build_s);
  for (int g = 0; g < 2; g++)
    if (!isnan(r.obj[g])) printf("guess %s: status %d, %d iterations, %.2f s, cost %.6g\n", g ? "zero" : "data", r.nlp_status[g], r.iters[g], r.solve_s[g], r.obj[g]);
  printf("kept guess %s\n", r.guess ? "zero" : "data");
  printf("%-18s %10s %12s %12s\n", "coordinate", "RMSE", "NJM RMSE", "peak |act|");
  for (int c = 0; c < m->ncoords; c++) {
    int tr_ = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
    double pk = 0;
    for (int k = 0; k < r.nt; k++) pk = fmax(pk, fabs(r.act[k * r.ncoords + c]));
    printf("%-18s %8.3f %s %10.2f  %10.2f\n", m->coords[c].name, r.rmse[c] * (tr_ ? 100 : 180 / M_PI), tr_ ? "cm " : "deg", r.rmse_tau[c], pk);
  }
  printf("Hicks 2015 thresholds exceeded by %d coordinates\n", track_result_hicks(&r, m));
  double pr = 0;
  for (int k = 0; k < r.nt * r.ncoords; k++) pr = fmax(pr, fabs(r.reserve[k]));
  printf("peak |reserve| %.2f N m\n", pr);
  for (int j = 0; j < m->njoints; j++) {
    if (strncmp(m->joints[j].name, "hip", 3) && strncmp(m->joints[j].name, "knee", 4) && strncmp(m->joints[j].name, "ankle", 5)) continue;
    double pk = 0, pky = 0;
    for (int k = 0; k < r.nt; k++) {
      const double *f = r.jrf + (size_t)k * 6 * r.njoints + 6 * j;
      pk = fmax(pk, sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])), pky = fmax(pky, -f[1]);
    }
    printf("joint %-10s peak |JRF| %.2f BW, peak compression (-Fy on child) %.2f BW\n", m->joints[j].name, pk / tr->body_weight, pky / tr->body_weight);
  }
  /* CMC muscle forces */
  DataTable *cmc = NULL;
  if (r.nmuscles && data_table_read(CASE "reference/CMC/walk_subject_Actuation_force.sto", NULL, &cmc, &de) == 0) {
    printf("%-14s %8s %8s %10s %10s %6s\n", "muscle", "peak F", "peak CMC", "RMS diff", "corr", "n");
    for (int j = 0; j < r.nmuscles; j++) {
      long c = data_table_find(cmc, m->muscles[s.muscles.index[j]].name);
      if (c < 0) continue;
      double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, sd = 0, px = 0, py = 0;
      int cnt = 0;
      const double *col = data_table_col(cmc, (size_t)c);
      for (int k = 0; k < r.nt; k++) {
        double t = r.t[k];
        if (t < cmc->time[0] || t > cmc->time[cmc->nrows - 1]) continue;
        size_t i = 0;
        while (i + 2 < cmc->nrows && cmc->time[i + 1] < t) i++;
        double w = (t - cmc->time[i]) / (cmc->time[i + 1] - cmc->time[i]);
        double y = col[i] * (1 - w) + col[i + 1] * w, x = r.f_tendon[k * r.nmuscles + j];
        sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y, sd += (x - y) * (x - y), cnt++;
        px = fmax(px, x), py = fmax(py, y);
      }
      if (cnt < 3) continue;
      double cov = sxy - sx * sy / cnt, vx = sxx - sx * sx / cnt, vy = syy - sy * sy / cnt;
      printf("%-14s %8.1f %8.1f %10.1f %10.3f %6d\n", m->muscles[s.muscles.index[j]].name, px, py, sqrt(sd / cnt),
             vx > 0 && vy > 0 ? cov / sqrt(vx * vy) : NAN, cnt);
    }
    data_table_free(cmc);
  }
  track_result_free(&r);
  track_spec_free(&s);
  data_trial_free(tr);
  osim_free(m);
  return rc;
}
