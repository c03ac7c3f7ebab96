/* test_path_sx.c: the polynomial surrogate on expression-graph scalars — values, q = 0, and
 * moment arms equal to -d length / d q through automatic differentiation. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/muscle.h"
#include "hypoload/path.h"

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

static const double spec_c[10] = {0.30, 0.010, -0.002, 0.0005, 0.020, 0.003, -0.0004, -0.001, 0.0002, 0.0001};

static void test_path_poly_sx_matches_numeric(void **state) {
  (void)state;
  double q[2] = {0.5, -0.3}, l, d[2];
  assert_int_equal(path_poly_eval(2, 3, spec_c, q, &l, d), 0);
  SxGraph *g = sx_graph_new();
  Sx x[4], y[4];
  sx_sym_vec(g, "x", 4, x);
  path_poly_sx(2, 3, spec_c, x, x + 2, &y[0], &y[1], &y[3]);
  /* y = (length, moment arm 1, moment arm 2, velocity) */
  SxVec vin = {"x", 4, x}, vout = {"y", 4, y};
  HlError err = {0};
  SxFunc *f = sx_func_new("poly", 1, &vin, 1, &vout, &err);
  if (!f) fail_msg("%s", err.msg);
  double w[2048], out[4];
  assert_true(sx_func_work(f) <= 2048);
  double in0[4] = {0.5, -0.3, 1, 2};
  sx_func_eval(f, (const double *const[]){in0}, (double *const[]){out}, w);
  NEAR(out[0], l, 1e-15);
  NEAR(out[1], d[0], 1e-15);
  NEAR(out[2], d[1], 1e-15);
  NEAR(out[3], 0.044089, 5e-7);
  double in1[4] = {0, 0, 1, 1};
  sx_func_eval(f, (const double *const[]){in1}, (double *const[]){out}, w);
  NEAR(out[0], 0.30, 1e-15);
  NEAR(out[1], -0.020, 1e-15);
  NEAR(out[2], -0.010, 1e-15);
  /* moment arm = -d length / d q through AD */
  SxFunc *j = sx_func_jacobian(f, 0, 0, &err);
  assert_non_null(j);
  assert_true(sx_func_work(j) <= 2048);
  const SxCsc *sp = sx_func_out_sparsity(j, 0);
  double jv[16];
  sx_func_eval(j, (const double *const[]){in0}, (double *const[]){jv}, w);
  NEAR(-jv[sx_csc_find(sp, 0, 0)], d[0], 1e-15);
  NEAR(-jv[sx_csc_find(sp, 0, 1)], d[1], 1e-15);
  sx_func_free(j);
  sx_func_free(f);
  sx_graph_free(g);
}

/* A surrogate picks its coordinates out of the model-wide q, qdot. */
static void test_path_surrogate_sx_selects_coordinates(void **state) {
  (void)state;
  PathSurrogate sur;
  memset(&sur, 0, sizeof sur);
  sur.n_dof = 2;
  sur.coord[0] = 3, sur.coord[1] = 1;
  sur.fit.order = 3;
  sur.fit.n_dof = 2;
  sur.fit.n_coef = 10;
  memcpy(sur.fit.coef, spec_c, sizeof spec_c);
  SxGraph *g = sx_graph_new();
  Sx q[5], qd[5], y[4];
  sx_sym_vec(g, "q", 5, q);
  sx_sym_vec(g, "qd", 5, qd);
  path_surrogate_sx(&sur, q, qd, &y[0], &y[1], &y[3]);
  SxVec in[2] = {{"q", 5, q}, {"qd", 5, qd}}, out = {"y", 4, y};
  SxFunc *f = sx_func_new("sur", 2, in, 1, &out, NULL);
  assert_non_null(f);
  double qv[5] = {9, -0.3, 9, 0.5, 9}, qdv[5] = {9, 2, 9, 1, 9}, yv[4], w[2048];
  assert_true(sx_func_work(f) <= 2048);
  sx_func_eval(f, (const double *const[]){qv, qdv}, (double *const[]){yv}, w);
  NEAR(yv[0], 0.306086, 5e-7);
  NEAR(yv[1], -0.018079, 5e-7);
  NEAR(yv[2], -0.013005, 5e-7);
  NEAR(yv[3], 0.044089, 5e-7);
  sx_func_free(f);
  sx_graph_free(g);
}

/* The chain the tracking problem uses: (q, qdot) -> surrogate (l_MT, v_MT, d) -> Hill residual
 * and joint moment d F_T; exact Jacobian through both against central differences. */
static void test_path_surrogate_drives_muscle(void **state) {
  (void)state;
  PathSurrogate sur;
  memset(&sur, 0, sizeof sur);
  sur.n_dof = 2, sur.coord[0] = 0, sur.coord[1] = 1;
  sur.fit.order = 3, sur.fit.n_dof = 2, sur.fit.n_coef = 10;
  memcpy(sur.fit.coef, spec_c, sizeof spec_c);
  sur.fit.coef[0] = 0.43; /* an MTU length near the worked example */
  MuscleParams p;
  HlError he = {0};
  assert_int_equal(muscle_params_make("rf", 1169, 0.1142, 0.3104, 0.08726646259971647, 10, 35, &p, &he), 0);
  SxGraph *g = sx_graph_new();
  Sx x[7]; /* q0, q1, qd0, qd1, a, ft, dft */
  sx_sym_vec(g, "x", 7, x);
  Sx l, d[2], v;
  path_surrogate_sx(&sur, x, x + 2, &l, d, &v);
  MuscleIn in = {x[4], x[5], x[6], l, v};
  MuscleOut o;
  muscle_hill(&p, &in, &o);
  Sx y[3] = {o.hill, sx_mul(d[0], o.force_tendon), sx_mul(d[1], o.force_tendon)};
  SxVec vin = {"x", 7, x}, vout = {"y", 3, y};
  SxFunc *f = sx_func_new("chain", 1, &vin, 1, &vout, NULL);
  SxFunc *j = sx_func_jacobian(f, 0, 0, NULL);
  assert_non_null(f);
  assert_non_null(j);
  double w[8192];
  assert_true(sx_func_work(f) <= 8192 && sx_func_work(j) <= 8192);
  double xv[7] = {0.1, -0.2, 1.5, -0.7, 0.6, 0.5, 2.0}, jv[21], yp[3], ym[3];
  sx_func_eval(j, (const double *const[]){xv}, (double *const[]){jv}, w);
  const SxCsc *sp = sx_func_out_sparsity(j, 0);
  for (int c = 0; c < 7; c++) {
    double save = xv[c], h = 1e-6 * fmax(1, fabs(save));
    xv[c] = save + h;
    sx_func_eval(f, (const double *const[]){xv}, (double *const[]){yp}, w);
    xv[c] = save - h;
    sx_func_eval(f, (const double *const[]){xv}, (double *const[]){ym}, w);
    xv[c] = save;
    for (uint32_t r = 0; r < 3; r++) {
      long pos = sx_csc_find(sp, r, (uint32_t)c);
      double ad = pos >= 0 ? jv[pos] : 0, fd = (yp[r] - ym[r]) / (2 * h);
      if (fabs(ad - fd) > 1e-6 * fmax(1, fabs(fd))) fail_msg("d y%u / d x%d: %.10g (AD) vs %.10g (FD)", r, c, ad, fd);
    }
  }
  /* the joint moments do not depend on the velocities, the residual does */
  assert_true(sx_csc_find(sp, 1, 2) < 0 && sx_csc_find(sp, 2, 3) < 0);
  assert_true(sx_csc_find(sp, 0, 2) >= 0 && sx_csc_find(sp, 0, 3) >= 0);
  sx_func_free(j);
  sx_func_free(f);
  sx_graph_free(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_path_poly_sx_matches_numeric),
      cmocka_unit_test(test_path_surrogate_sx_selects_coordinates),
      cmocka_unit_test(test_path_surrogate_drives_muscle),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
