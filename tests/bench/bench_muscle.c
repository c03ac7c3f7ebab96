/* bench_muscle.c: timings of the muscle, contact and path code (make bench-muscle), and the
 * spec-size surrogate fit (5000 poses, 40 right-leg MTUs of the Rajagopal model). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "hypoload/arena.h"
#include "hypoload/contact.h"
#include "hypoload/muscle.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"

#define CASE04 "../shared/oracle/04_rajagopal2015_run_muscle_geometry/"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int bench_muscles(void) {
  enum { NM = 80 };
  double t0 = now();
  SxGraph *g = sx_graph_new();
  Sx x[5 * NM], y[3 * NM];
  sx_sym_vec(g, "x", 5 * NM, x);
  HlError he = {0};
  for (int k = 0; k < NM; k++) {
    MuscleParams p;
    muscle_params_make("m", 500 + 10 * k, 0.05 + 0.001 * k, 0.2 + 0.002 * k, 0.1, 10, 35, &p, &he);
    MuscleIn in = {x[5 * k], x[5 * k + 1], x[5 * k + 2], x[5 * k + 3], x[5 * k + 4]};
    MuscleOut o;
    muscle_hill(&p, &in, &o);
    y[3 * k] = o.hill;
    muscle_activation_constraints(in.a, in.dft, &y[3 * k + 1], &y[3 * k + 2]);
  }
  SxVec vin = {"x", 5 * NM, x}, vout = {"y", 3 * NM, y};
  SxFunc *f = sx_func_new("muscles", 1, &vin, 1, &vout, NULL);
  SxFunc *j = sx_func_jacobian(f, 0, 0, NULL);
  double t_build = now() - t0;
  if (!f || !j) return -1;
  double *w = hl_malloc(sizeof(double) * (sx_func_work(j) > sx_func_work(f) ? sx_func_work(j) : sx_func_work(f)));
  double in[5 * NM], out[3 * NM], jv[5 * 3 * NM];
  for (int k = 0; k < NM; k++) {
    in[5 * k] = 0.5, in[5 * k + 1] = 0.4, in[5 * k + 2] = 1.0;
    in[5 * k + 3] = 0.2 + 0.002 * k + 0.06, in[5 * k + 4] = -0.1;
  }
  const double *pin[1] = {in};
  double *pout[1] = {out}, *pj[1] = {jv};
  int reps = 2000;
  t0 = now();
  for (int r = 0; r < reps; r++) sx_func_eval(f, pin, pout, w);
  double t_eval = (now() - t0) / reps;
  t0 = now();
  for (int r = 0; r < reps; r++) sx_func_eval(j, pin, pj, w);
  double t_jac = (now() - t0) / reps;
  printf("muscles (80 MTUs: Hill residual + 2 activation constraints):\n");
  printf("  build graph + function + Jacobian function: %.1f ms; tape %u instr (Jacobian %u, %u nonzeros)\n",
         1e3 * t_build, sx_func_n_instr(f), sx_func_n_instr(j), sx_func_out_sparsity(j, 0)->nnz);
  printf("  evaluation (tape VM): %.2f us per call = %.1f ns per muscle; Jacobian %.2f us\n",
         1e6 * t_eval, 1e9 * t_eval / NM, 1e6 * t_jac);
  hl_free(w);
  sx_func_free(j);
  sx_func_free(f);
  sx_graph_free(g);
  return 0;
}

static int bench_contact(void) {
  enum { NS = 12 };
  SxGraph *g = sx_graph_new();
  Sx b[18], p[4 * NS], y[3 * NS];
  sx_sym_vec(g, "b", 18, b);
  sx_sym_vec(g, "p", 4 * NS, p);
  ContactConsts k = contact_default_consts();
  ContactBody body;
  for (int i = 0; i < 3; i++)
    for (int jj = 0; jj < 3; jj++) body.rot.m[i][jj] = b[3 * i + jj];
  body.origin = sx_v3(b[9], b[10], b[11]);
  body.vel = sx_v3(b[12], b[13], b[14]);
  body.omega = sx_v3(b[15], b[16], b[17]);
  for (int s = 0; s < NS; s++) {
    ContactSphere sp = {sx_num(g, 1e6), sx_num(g, 2), sx_num(g, 0.02), sx_v3(p[4 * s], p[4 * s + 1], p[4 * s + 2])};
    ContactOut o;
    contact_sphere(&k, &sp, &body, &o);
    y[3 * s] = o.force.x, y[3 * s + 1] = o.force.y, y[3 * s + 2] = o.force.z;
  }
  SxVec vin[2] = {{"b", 18, b}, {"p", 4 * NS, p}}, vout = {"F", 3 * NS, y};
  SxFunc *f = sx_func_new("contact", 2, vin, 1, &vout, NULL);
  SxFunc *j = sx_func_jacobian(f, 0, 0, NULL);
  if (!f || !j) return -1;
  double *w = hl_malloc(sizeof(double) * (sx_func_work(j) > sx_func_work(f) ? sx_func_work(j) : sx_func_work(f)));
  double bv[18] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.015, 0, 0.1, -0.2, 0.05, 0.1, 0.2, 0.3};
  double pv[4 * NS], out[3 * NS], jv[18 * 3 * NS];
  for (int s = 0; s < NS; s++) pv[4 * s] = 0.01 * s, pv[4 * s + 1] = -0.01, pv[4 * s + 2] = 0.005 * s, pv[4 * s + 3] = 0;
  const double *in[2] = {bv, pv};
  double *po[1] = {out}, *pj[1] = {jv};
  int reps = 5000;
  double t0 = now();
  for (int r = 0; r < reps; r++) sx_func_eval(f, in, po, w);
  double te = (now() - t0) / reps;
  t0 = now();
  for (int r = 0; r < reps; r++) sx_func_eval(j, in, pj, w);
  double tj = (now() - t0) / reps;
  printf("contact (12 spheres on one body):\n  evaluation %.2f us per call (%.0f ns per sphere); Jacobian w.r.t. body state %.2f us\n",
         1e6 * te, 1e9 * te / NS, 1e6 * tj);
  hl_free(w);
  sx_func_free(j);
  sx_func_free(f);
  sx_graph_free(g);
  return 0;
}

static int bench_paths(void) {
  OsimModel *m = NULL;
  HlError oe = {0};
  HlError he = {0};
  if (osim_read_file(CASE04 "model/subject01_RRA_Adjusted.osim", &m, &oe) != 0) {
    fprintf(stderr, "%s\n", oe.msg);
    return -1;
  }
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  if (path_set_new(m, 0, &ps, NULL, &he) != 0 || path_model_fk_new(m, &fk, &he) != 0) {
    fprintf(stderr, "%s\n", he.msg);
    return -1;
  }
  double *q = hl_calloc((size_t)m->ncoords, sizeof(double));
  for (int c = 0; c < m->ncoords; c++) q[c] = m->coords[c].default_value;
  double *work = hl_malloc(sizeof(double) * path_eval_work(ps)), l[80], arm[80 * 6];
  const char *cn[6] = {"hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r", "subtalar_angle_r"};
  int coords[6];
  double lo[6], hi[6];
  unsigned char strat[6] = {1, 0, 0, 1, 1, 0};
  for (int i = 0; i < 6; i++) {
    coords[i] = osim_find_coord(m, cn[i]);
    lo[i] = m->coords[coords[i]].range[0];
    hi[i] = m->coords[coords[i]].range[1];
  }
  lo[5] = -20 * M_PI / 180, hi[5] = 20 * M_PI / 180;
  int reps = 200;
  double t0 = now();
  for (int r = 0; r < reps; r++) path_eval_all(ps, path_model_fk, fk, q, 0, coords, l, NULL, NULL, NULL, work, &he);
  double tl = (now() - t0) / reps;
  t0 = now();
  for (int r = 0; r < reps; r++) path_eval_all(ps, path_model_fk, fk, q, 6, coords, l, arm, NULL, NULL, work, &he);
  double ta = (now() - t0) / reps;
  printf("paths (Rajagopal 2015, 80 MTUs, 46 cylinder wraps):\n  lengths of all MTUs %.1f us per pose; with moment arms about 6 coordinates %.0f us\n",
         1e6 * tl, 1e6 * ta);
  int muscles[40], n = 0;
  for (int k = 0; k < m->nmuscles; k++) {
    size_t len = strlen(m->muscles[k].name);
    if (strcmp(m->muscles[k].name + len - 2, "_r") == 0) muscles[n++] = k;
  }
  static PathSurrogate sur[40];
  PathFitSpec spec = {.n_coords = 6, .coords = coords, .lo = lo, .hi = hi, .stratified = strat,
                      .n_samples = 5000, .seed = 2024, .poly = path_poly_default_options()};
  t0 = now();
  if (path_fit_model(ps, path_model_fk, fk, q, &spec, n, muscles, NULL, sur, &he) != 0) {
    fprintf(stderr, "%s\n", he.msg);
    return -1;
  }
  double tf = now() - t0;
  int hist[10] = {0}, unmet = 0;
  double wl = 0, wd = 0;
  for (int i = 0; i < n; i++) {
    hist[sur[i].fit.order]++;
    unmet += sur[i].status != 0;
    wl = fmax(wl, sur[i].fit.rms_length);
    for (int u = 0; u < sur[i].n_dof; u++) wd = fmax(wd, sur[i].fit.rms_arm[u]);
  }
  printf("surrogates (5000 poses, 6 coordinates, 40 MTUs): %.1f s in all (geometry + fits)\n", tf);
  printf("  orders:");
  for (int p = 3; p <= 9; p++) printf(" %d:%d", p, hist[p]);
  printf("; worst fit RMS length %.2e m, moment arm %.2e m; %d kept order 9 above 3 mm\n", wl, wd, unmet);
  for (int i = 0; i < n; i++) {
    double md = 0;
    for (int u = 0; u < sur[i].n_dof; u++) md = fmax(md, sur[i].fit.max_arm[u]);
    printf("  %-14s dof %d order %d  RMS/max length %.2e/%.2e m  max RMS/max arm %.2e/%.2e m\n",
           m->muscles[sur[i].muscle].name, sur[i].n_dof, sur[i].fit.order, sur[i].fit.rms_length,
           sur[i].fit.max_length, fmax(sur[i].fit.rms_arm[0], fmax(sur[i].fit.rms_arm[1], fmax(sur[i].fit.rms_arm[2], sur[i].fit.rms_arm[3]))), md);
  }
  hl_free(q);
  hl_free(work);
  path_model_fk_free(fk);
  path_set_free(ps);
  osim_free(m);
  return 0;
}

int main(void) {
  if (bench_muscles() || bench_contact() || bench_paths()) return 1;
  return 0;
}
