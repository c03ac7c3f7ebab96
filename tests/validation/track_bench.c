/* track_bench.c: times one tracking solve of the bundled hopper2d on a synthetic bounce in
 * contact (track_hopper.h) with contact spheres and, optionally, its 15 muscles; prints the
 * figures of docs/PERFORMANCE.md "Tracking". Usage (from the project root):
 *   track_bench [N [MUSCLES [CODEGEN [BOUNCE [T [SUPPORT]]]]]]
 * N intervals (50), MUSCLES 1/0 (1), CODEGEN 1/0 (1), BOUNCE knee-bend amplitude theta in rad
 * (0.25: hip theta, knee 2 theta, ankle theta), T duration in s (0.5), SUPPORT in BW (0). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hypoload/track.h"
#include "track_hopper.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
  int N = argc > 1 ? atoi(argv[1]) : 50, muscles = argc > 2 ? atoi(argv[2]) : 1;
  int codegen = argc > 3 ? atoi(argv[3]) : 1;
  double bounce = argc > 4 ? atof(argv[4]) : 0.25, T = argc > 5 ? atof(argv[5]) : 0.5;
  double sup = argc > 6 ? atof(argv[6]) : 0;
  OsimModel *m = NULL;
  HlError oe;
  if (osim_read_file("stdlib/models/hopper2d.osim", &m, &oe)) {
    fprintf(stderr, "%s\n", oe.msg);
    return 1;
  }
  DataTrial tr;
  if (hopper_trial(m, T, 101, bounce, 0.01 * (1 - sup), sup, &tr)) {
    fprintf(stderr, "track_bench: synthetic trial failed\n");
    return 1;
  }
  TrackSpec s;
  HlError err = {0};
  double t0 = now();
  if (track_spec_defaults(&s, m, &tr, &err) || (muscles && track_spec_add_muscles(&s, 2000, &err))) {
    fprintf(stderr, "%s\n", err.msg);
    return 1;
  }
  double t_fit = now() - t0;
  s.solver.N = N, s.solver.guesses = TRACK_GUESS_DATA, s.solver.codegen = codegen;
  s.solver.print_level = getenv("TRACK_PRINT") ? atoi(getenv("TRACK_PRINT")) : 0;
  if (getenv("TRACK_FREE")) s.contact.free = atoi(getenv("TRACK_FREE")); /* contact parameters */
  if (getenv("TRACK_MU")) s.contact.consts.mu_static = s.contact.consts.mu_dynamic = atof(getenv("TRACK_MU")), s.contact.consts.mu_viscous = 0; /* diagnostics */
  /* TRACK_IPOPT="key=value key=value ...": extra IPOPT options */
  NlpOption xo[32];
  char xbuf[1024] = "";
  if (getenv("TRACK_IPOPT")) snprintf(xbuf, sizeof xbuf, "%s", getenv("TRACK_IPOPT"));
  for (char *tok = strtok(xbuf, " "); tok && s.solver.n_ipopt_options < 32; tok = strtok(NULL, " ")) {
    char *eq = strchr(tok, '=');
    if (!eq) continue;
    *eq = 0;
    xo[s.solver.n_ipopt_options++] = (NlpOption){tok, eq + 1};
  }
  s.solver.ipopt_options = xo;
  TrackResult r;
  t0 = now();
  int rc = track_solve(&s, &r, &err);
  double t_all = now() - t0;
  if (rc < 0) {
    fprintf(stderr, "%s\n", err.msg);
    return 3;
  }
  printf("hopper2d bounce %.2f rad, T %.2f s, support %.2f BW, N = %d, %d muscles, %d spheres, codegen %d\n", bounce, T, sup, N,
         r.nmuscles, r.nspheres, codegen);
  printf("surrogate fit %.2f s; build (graphs, derivatives%s) %.2f s; solve %.2f s (%d iterations, %.3f s/iter; evaluation %.2f s = %.0f%%, "
         "IPOPT + MUMPS %.2f s); total %.2f s\n",
         t_fit, codegen ? ", compile" : "", r.build_s, r.solve_s[0], r.iters[0], r.iters[0] ? r.solve_s[0] / r.iters[0] : 0,
         r.eval_s[0], r.solve_s[0] > 0 ? 100 * r.eval_s[0] / r.solve_s[0] : 0, r.solve_s[0] - r.eval_s[0], t_all);
  printf("CPU: solve %.2f s (%.3f s/iter), evaluation %.2f s, IPOPT + MUMPS %.2f s\n", r.cpu_s[0], r.iters[0] ? r.cpu_s[0] / r.iters[0] : 0,
         r.eval_cpu_s[0], r.cpu_s[0] - r.eval_cpu_s[0]);
  double mx = 0;
  for (int k = 0; k < r.nt; k++) mx = fmax(mx, r.grf[3 * k + 1]);
  printf("K %.4g N/m^2, c %.3g s/m, peak GRF_y %.1f N (%.2f BW), max dynamics residual %.3g, Hicks over %d\n", r.contact_k,
         r.contact_c, mx, mx / tr.body_weight, r.max_residual, track_result_hicks(&r, m));
  printf("%s\n", r.message);
  printf("RMSE:");
  for (int c = 0; c < m->ncoords; c++)
    printf(" %s %.2f%s", m->coords[c].name, r.rmse[c] * (m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? 100 : 180 / M_PI),
           m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? " cm" : " deg");
  printf("\n");
  track_result_free(&r);
  track_spec_free(&s);
  hopper_trial_free(&tr);
  osim_free(m);
  return rc ? 2 : 0;
}
