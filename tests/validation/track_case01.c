/* track_case01.c: tracks the walking trial of oracle case 01 (gait10dof18musc) and prints the
 * figures of docs/VALIDATION.md "Tracking". Usage (from the project root):
 *   track_case01 [T0 T1 N [GUESSES [CODEGEN]]]   window in s (0 0 = the trial's crop window) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/track.h"

#define CASE "../shared/oracle/01_gait10dof18musc_walk/"

int main(int argc, char **argv) {
  double t0 = argc > 2 ? atof(argv[1]) : 0, t1 = argc > 2 ? atof(argv[2]) : 0;
  int N = argc > 3 ? atoi(argv[3]) : 50, guesses = argc > 4 ? atoi(argv[4]) : 3;
  int codegen = argc > 5 ? atoi(argv[5]) : 1;
  OsimModel *m = NULL;
  OsimErr oe;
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
  DataError de;
  if (data_trial_load(&ds, &tr, &de)) {
    fprintf(stderr, "%s\n", de.msg);
    return 1;
  }
  char buf[512];
  data_trial_summary_format(tr, buf, sizeof buf);
  printf("%s\n", buf);
  TrackSpec s;
  char err[512];
  if (track_spec_defaults(&s, m, tr, err, sizeof err)) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  if (t1 > t0) s.t0 = t0, s.t1 = t1;
  s.N = N, s.guesses = guesses, s.codegen = codegen;
  s.print_level = getenv("TRACK_PRINT") ? atoi(getenv("TRACK_PRINT")) : 0;
  printf("window [%.3f, %.3f] s, N = %d, degree %d, roles:", s.t0, s.t1, s.N, s.degree);
  for (int c = 0; c < m->ncoords; c++) printf(" %s=%d", m->coords[c].name, s.role[c]);
  printf("\n");
  TrackResult r;
  int rc = track_solve(&s, &r, err, sizeof err);
  if (rc < 0) {
    fprintf(stderr, "%s\n", err);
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
  track_result_free(&r);
  track_spec_free(&s);
  data_trial_free(tr);
  osim_free(m);
  return rc;
}
