/* test_path_poly.c: polynomial surrogates (basis order, the spec's worked example, fitting,
 * order selection, sampling) and cylinder wrapping against an independent shortest path. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/path.h"

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

static void test_path_poly_basis_order_and_count(void **state) {
  (void)state;
  assert_int_equal(path_poly_n_coef(2, 3), 10);
  assert_int_equal(path_poly_n_coef(4, 9), 715);
  assert_int_equal(path_poly_n_coef(1, 5), 6);
  assert_int_equal(path_poly_n_coef(5, 3), 0);
  assert_int_equal(path_poly_n_coef(2, 10), 0);
  unsigned char e[20];
  assert_int_equal(path_poly_exponents(2, 3, e), 10);
  const unsigned char ref[20] = {0, 0, 0, 1, 0, 2, 0, 3, 1, 0, 1, 1, 1, 2, 2, 0, 2, 1, 3, 0};
  assert_memory_equal(e, ref, 20);
  static unsigned char big[715 * 4];
  assert_int_equal(path_poly_exponents(4, 9, big), 715);
  for (int k = 0; k < 715; k++) assert_true(big[4 * k] + big[4 * k + 1] + big[4 * k + 2] + big[4 * k + 3] <= 9);
}

static const double spec_c[10] = {0.30, 0.010, -0.002, 0.0005, 0.020, 0.003, -0.0004, -0.001, 0.0002, 0.0001};

/* FORMULATION.md 5.2: n = 2, p = 3 at q = (0.5, -0.3), qdot = (1, 2). */
static void test_path_poly_spec_example(void **state) {
  (void)state;
  double q[2] = {0.5, -0.3}, l, d[2];
  assert_int_equal(path_poly_eval(2, 3, spec_c, q, &l, d), 0);
  NEAR(l, 0.306086, 5e-7);
  NEAR(d[0], -0.018079, 5e-7);
  NEAR(d[1], -0.013005, 5e-7);
  NEAR(-(d[0] * 1 + d[1] * 2), 0.044089, 5e-7);
}

/* A length that is exactly a cubic in 2 DOF is recovered exactly at order 3, and the order
 * search stops there; a non-polynomial length needs a higher order. */
static void test_path_poly_fit_recovers_polynomial(void **state) {
  (void)state;
  enum { S = 400 };
  double lo[2] = {-1.2, -2.0}, hi[2] = {1.5, 0.2};
  unsigned char strat[2] = {1, 0};
  static double q[S * 2], l[S], d[S * 2];
  assert_int_equal(path_poly_sample(S, 2, lo, hi, strat, 42, q), 0);
  for (int s = 0; s < S; s++) path_poly_eval(2, 3, spec_c, q + 2 * s, &l[s], d + 2 * s);
  PathPolyFit fit;
  HlError he = {0};
  PathPolyOptions opt = path_poly_default_options();
  assert_int_equal(path_poly_fit_auto(S, 2, q, l, d, &opt, &fit, &he), 0);
  assert_int_equal(fit.order, 3);
  assert_true(fit.accepted);
  for (int k = 0; k < 10; k++) NEAR(fit.coef[k], spec_c[k], 1e-12);
  assert_true(fit.rms_length < 1e-14 && fit.max_arm[1] < 1e-13);
  /* non-polynomial: l = 0.3 + 0.05 sin(2 q1) cos(q2); order 3 misses a tight threshold */
  for (int s = 0; s < S; s++) {
    double a = q[2 * s], b = q[2 * s + 1];
    l[s] = 0.3 + 0.05 * sin(2 * a) * cos(b);
    d[2 * s] = -0.1 * cos(2 * a) * cos(b);
    d[2 * s + 1] = 0.05 * sin(2 * a) * sin(b);
  }
  opt.tol_length = opt.tol_moment_arm = 1e-4;
  assert_int_equal(path_poly_fit_auto(S, 2, q, l, d, &opt, &fit, &he), 0);
  assert_true(fit.order > 3 && fit.order <= 9);
  assert_true(fit.rms_length <= 1e-4);
  /* impossible threshold: order 9 kept, with the info status */
  opt.tol_length = 1e-15;
  assert_int_equal(path_poly_fit_auto(S, 2, q, l, d, &opt, &fit, &he), 1);
  assert_int_equal(fit.order, 9);
  assert_false(fit.accepted);
}

static void test_path_poly_fit_rejects_bad_input(void **state) {
  (void)state;
  double q[6] = {0, 0, 0, 0, 0, 0}, l[3] = {1, 1, 1}, d[6] = {0};
  PathPolyFit fit;
  HlError he = {0};
  /* too few samples for the coefficients */
  assert_int_equal(path_poly_fit(3, 2, q, l, d, 5, &fit, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "too few"));
  /* constant poses: rank deficient */
  static double q2[60 * 2], l2[60], d2[60 * 2];
  memset(q2, 0, sizeof q2);
  assert_int_equal(path_poly_fit(60, 2, q2, l2, d2, 3, &fit, &he), HL_ERR_NUMERIC);
  assert_non_null(strstr(he.msg, "rank deficient"));
  assert_int_equal(path_poly_fit(60, 5, q2, l2, d2, 3, &fit, &he), HL_ERR_INPUT);
  /* allocation failure at each of the fit's allocations: clean error, no leak */
  static double q3[200 * 2], l3[200], d3[200 * 2];
  double lo[2] = {-1, -1}, hi[2] = {1, 1};
  path_poly_sample(200, 2, lo, hi, NULL, 3, q3);
  for (int s = 0; s < 200; s++) path_poly_eval(2, 3, spec_c, q3 + 2 * s, &l3[s], d3 + 2 * s);
  int ok = 0;
  for (long k = 1; k < 10 && !ok; k++) {
    hl_alloc_fail_at(k);
    int st = path_poly_fit(200, 2, q3, l3, d3, 3, &fit, &he);
    hl_alloc_fail_at(0);
    if (st == 0) ok = 1;
    else assert_non_null(strstr(he.msg, "out of memory"));
  }
  assert_true(ok);
}

static void test_path_poly_sampling_is_stratified_and_deterministic(void **state) {
  (void)state;
  enum { S = 5000 };
  static double q[S * 2], q2[S * 2];
  double lo[2] = {-70 * M_PI / 180, -30 * M_PI / 180}, hi[2] = {90 * M_PI / 180, 30 * M_PI / 180};
  unsigned char strat[2] = {1, 0};
  assert_int_equal(path_poly_sample(S, 2, lo, hi, strat, 7, q), 0);
  assert_int_equal(path_poly_sample(S, 2, lo, hi, strat, 7, q2), 0);
  assert_memory_equal(q, q2, sizeof q);
  static int hits[S];
  memset(hits, 0, sizeof hits);
  for (int s = 0; s < S; s++) {
    for (int c = 0; c < 2; c++) assert_true(q[2 * s + c] >= lo[c] && q[2 * s + c] <= hi[c]);
    int k = (int)((q[2 * s] - lo[0]) / (hi[0] - lo[0]) * S);
    hits[k < S ? k : S - 1]++;
  }
  for (int k = 0; k < S; k++) assert_int_equal(hits[k], 1); /* one draw per stratum */
  /* shuffled: not sorted */
  int ascending = 0;
  for (int s = 1; s < S; s++) ascending += q[2 * s] > q[2 * s - 2];
  assert_true(ascending > S / 3 && ascending < 2 * S / 3);
  unsigned char sp[3];
  double arms[4 * 3] = {0.01, 0, 1e-6, 0.02, 0, 1e-6, -0.01, 0, 1e-6, 0.0, 0, 1e-6};
  assert_int_equal(path_poly_spanned(4, 3, arms, 1e-4, sp), 1);
  assert_true(sp[0] && !sp[1] && !sp[2]);
}

/* ---- cylinder wrapping ------------------------------------------------------------------- */

/* Independent check: the length |p1 - A| + helix(A, B) + |B - p2| over surface points
 * A = (R, phiA, zA), B = (R, phiB, zB), the helix going from phiA to phiB in direction dir
 * (+1 counter-clockwise). The straight parts must touch the surface tangentially, which fixes
 * phiA and phiB; the heights are found by cyclic golden-section searches (the length is convex
 * in them). */
static double path_len(const double *p1, const double *p2, double R, int dir, const double *v) {
  double A[3] = {R * cos(v[0]), R * sin(v[0]), v[1]}, B[3] = {R * cos(v[2]), R * sin(v[2]), v[3]};
  double dphi = dir * (v[2] - v[0]);
  while (dphi < 0) dphi += 2 * M_PI;
  while (dphi >= 2 * M_PI) dphi -= 2 * M_PI;
  double la = sqrt(pow(p1[0] - A[0], 2) + pow(p1[1] - A[1], 2) + pow(p1[2] - A[2], 2));
  double lb = sqrt(pow(p2[0] - B[0], 2) + pow(p2[1] - B[1], 2) + pow(p2[2] - B[2], 2));
  return la + sqrt(pow(R * dphi, 2) + pow(v[3] - v[1], 2)) + lb;
}
static double brute_wrap(const double *p1, const double *p2, double R, int dir) {
  double v[4];
  v[0] = atan2(p1[1], p1[0]) + dir * acos(R / hypot(p1[0], p1[1]));
  v[2] = atan2(p2[1], p2[0]) - dir * acos(R / hypot(p2[0], p2[1]));
  v[1] = p1[2];
  v[3] = p2[2];
  for (int sweep = 0; sweep < 200; sweep++) {
    for (int i = 1; i < 4; i += 2) {
      double a = v[i] - 0.2, b = v[i] + 0.2, gr = 0.6180339887498949;
      for (int it = 0; it < 90; it++) {
        double c = b - gr * (b - a), d = a + gr * (b - a), vc[4], vd[4];
        memcpy(vc, v, sizeof vc);
        memcpy(vd, v, sizeof vd);
        vc[i] = c;
        vd[i] = d;
        if (path_len(p1, p2, R, dir, vc) < path_len(p1, p2, R, dir, vd)) b = d;
        else a = c;
      }
      v[i] = 0.5 * (a + b);
    }
  }
  return path_len(p1, p2, R, dir, v);
}

static double seg(const double *a, const double *b) {
  return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

static void test_path_wrap_cylinder_is_the_shortest_path(void **state) {
  (void)state;
  PathCylinder cyl = {.radius = 0.02, .length = 0.2, .axis = 0, .sign = 0};
  double p1[3] = {-0.1, 0.005, -0.01}, p2[3] = {0.08, 0.012, 0.03}, r1[3], r2[3], wl;
  int st = path_wrap_cylinder(&cyl, p1, p2, r1, r2, &wl);
  assert_int_equal(st, PATH_WRAP_MANDATORY);
  double total = seg(p1, r1) + wl + seg(r2, p2);
  /* over the top (+y), going clockwise seen from +z */
  double ref = brute_wrap(p1, p2, 0.02, -1);
  /* no path of this family is shorter; the search converges to it from above */
  assert_true(total <= ref + 1e-12);
  NEAR(total, ref, 1e-7);
  NEAR(hypot(r1[0], r1[1]), 0.02, 1e-15);
  NEAR(hypot(r2[0], r2[1]), 0.02, 1e-15);
  assert_true(r1[1] > 0 && r2[1] > 0);
  /* the straight segments are tangent: (r1 - p1) is perpendicular to the radius at r1 */
  NEAR((r1[0] - p1[0]) * r1[0] + (r1[1] - p1[1]) * r1[1], 0.0, 1e-15);
  /* planar case in closed form */
  double q1[3] = {-0.1, 0.005, 0}, q2[3] = {0.1, 0.005, 0};
  st = path_wrap_cylinder(&cyl, q1, q2, r1, r2, &wl);
  double d = hypot(0.1, 0.005), s = sqrt(d * d - 0.0004);
  double arc = 0.02 * (M_PI - 2 * atan(0.05) - 2 * acos(0.02 / d));
  NEAR(seg(q1, r1) + wl + seg(r2, q2), 2 * s + arc, 1e-15);
  NEAR(wl, arc, 1e-15);
}

static void test_path_wrap_cylinder_quadrant_forces_the_side(void **state) {
  (void)state;
  /* the line passes above the axis, but only the -y half may be wrapped: the long way round */
  PathCylinder cyl = {.radius = 0.02, .length = 0.2, .axis = 1, .sign = -1};
  double p1[3] = {-0.1, 0.005, -0.01}, p2[3] = {0.08, 0.012, 0.03}, r1[3], r2[3], wl;
  int st = path_wrap_cylinder(&cyl, p1, p2, r1, r2, &wl);
  assert_int_equal(st, PATH_WRAP_WRAPPED);
  assert_true(r1[1] < 0 && r2[1] < 0);
  double ref = brute_wrap(p1, p2, 0.02, 1);
  assert_true(seg(p1, r1) + wl + seg(r2, p2) <= ref + 1e-12);
  NEAR(seg(p1, r1) + wl + seg(r2, p2), ref, 1e-7);
  /* +y quadrant: the short way, same as unconstrained */
  cyl.sign = 1;
  st = path_wrap_cylinder(&cyl, p1, p2, r1, r2, &wl);
  assert_int_equal(st, PATH_WRAP_MANDATORY);
  assert_true(r1[1] > 0 && r2[1] > 0);
  /* +y quadrant, line well below the cylinder with both points on the +y side... no: both
   * points above, line not touching: no wrap */
  double a1[3] = {-0.1, 0.05, 0}, a2[3] = {0.1, 0.06, 0};
  assert_int_equal(path_wrap_cylinder(&cyl, a1, a2, r1, r2, &wl), PATH_WRAP_NONE);
}

static void test_path_wrap_cylinder_no_wrap_cases(void **state) {
  (void)state;
  PathCylinder cyl = {.radius = 0.02, .length = 0.1, .axis = 0, .sign = 0};
  double r1[3], r2[3], wl;
  /* misses */
  assert_int_equal(path_wrap_cylinder(&cyl, (double[]){-0.1, 0.03, 0}, (double[]){0.1, 0.025, 0}, r1, r2, &wl), PATH_WRAP_NONE);
  /* an end inside */
  assert_int_equal(path_wrap_cylinder(&cyl, (double[]){0.01, 0.0, 0}, (double[]){0.1, 0.025, 0}, r1, r2, &wl), PATH_WRAP_INSIDE);
  /* beyond the cylinder's ends */
  assert_int_equal(path_wrap_cylinder(&cyl, (double[]){-0.1, 0.005, 0.2}, (double[]){0.1, 0.005, 0.2}, r1, r2, &wl), PATH_WRAP_NONE);
  assert_int_equal(wl, 0);
  int ax, sg;
  assert_int_equal(path_quadrant_parse("-y", &ax, &sg), 0);
  assert_true(ax == 1 && sg == -1);
  assert_int_equal(path_quadrant_parse("+x", &ax, &sg), 0);
  assert_true(ax == 0 && sg == 1);
  assert_int_equal(path_quadrant_parse("all", &ax, &sg), 0);
  assert_int_equal(sg, 0);
  assert_int_equal(path_quadrant_parse("diagonal", &ax, &sg), -1);
}

/* Sphere: planar closed form, invariance under rotation, quadrant side, no-wrap cases. */
static void rot3(const double *axis_angle, const double *x, double *y) {
  double th = sqrt(axis_angle[0] * axis_angle[0] + axis_angle[1] * axis_angle[1] + axis_angle[2] * axis_angle[2]);
  double k[3] = {axis_angle[0] / th, axis_angle[1] / th, axis_angle[2] / th}, c = cos(th), s = sin(th);
  double kx[3] = {k[1] * x[2] - k[2] * x[1], k[2] * x[0] - k[0] * x[2], k[0] * x[1] - k[1] * x[0]};
  double kd = k[0] * x[0] + k[1] * x[1] + k[2] * x[2];
  for (int i = 0; i < 3; i++) y[i] = x[i] * c + kx[i] * s + k[i] * kd * (1 - c);
}

static void test_path_wrap_sphere_geodesic(void **state) {
  (void)state;
  PathSphere sph = {.radius = 0.02, .axis = 0, .sign = 0};
  double q1[3] = {-0.1, 0.005, 0}, q2[3] = {0.1, 0.005, 0}, r1[3], r2[3], wl;
  assert_int_equal(path_wrap_sphere(&sph, q1, q2, r1, r2, &wl), PATH_WRAP_MANDATORY);
  double d = hypot(0.1, 0.005), s = sqrt(d * d - 0.0004);
  double arc = 0.02 * (M_PI - 2 * atan(0.05) - 2 * acos(0.02 / d));
  NEAR(seg(q1, r1) + wl + seg(r2, q2), 2 * s + arc, 1e-15);
  assert_true(r1[1] > 0 && r2[1] > 0);
  NEAR(sqrt(r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2]), 0.02, 1e-15);
  /* any rotation of the configuration gives the same length */
  double aa[3] = {0.3, -1.1, 0.7}, p1[3], p2[3];
  rot3(aa, q1, p1);
  rot3(aa, q2, p2);
  assert_int_equal(path_wrap_sphere(&sph, p1, p2, r1, r2, &wl), PATH_WRAP_MANDATORY);
  NEAR(seg(p1, r1) + wl + seg(r2, p2), 2 * s + arc, 1e-14);
  /* -y quadrant: the far side, the long way round the great circle */
  sph.axis = 1, sph.sign = -1;
  assert_int_equal(path_wrap_sphere(&sph, q1, q2, r1, r2, &wl), PATH_WRAP_WRAPPED);
  assert_true(r1[1] < 0 && r2[1] < 0);
  double arc_far = 0.02 * (M_PI + 2 * atan(0.05) - 2 * acos(0.02 / d));
  NEAR(seg(q1, r1) + wl + seg(r2, q2), 2 * s + arc_far, 1e-12);
  /* misses, inside, through the centre */
  sph.sign = 0;
  assert_int_equal(path_wrap_sphere(&sph, (double[]){-0.1, 0.03, 0}, (double[]){0.1, 0.03, 0}, r1, r2, &wl), PATH_WRAP_NONE);
  assert_int_equal(path_wrap_sphere(&sph, (double[]){0.01, 0, 0}, (double[]){0.1, 0.03, 0}, r1, r2, &wl), PATH_WRAP_INSIDE);
  assert_int_equal(path_wrap_sphere(&sph, (double[]){-0.1, 0, 0}, (double[]){0.1, 0, 0}, r1, r2, &wl), PATH_WRAP_MANDATORY);
  NEAR(seg((double[]){-0.1, 0, 0}, r1) + wl + seg(r2, (double[]){0.1, 0, 0}), 2 * sqrt(0.01 - 0.0004) + 0.02 * (M_PI - 2 * acos(0.2)), 1e-15);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_path_poly_basis_order_and_count),
      cmocka_unit_test(test_path_poly_spec_example),
      cmocka_unit_test(test_path_poly_fit_recovers_polynomial),
      cmocka_unit_test(test_path_poly_fit_rejects_bad_input),
      cmocka_unit_test(test_path_poly_sampling_is_stratified_and_deterministic),
      cmocka_unit_test(test_path_wrap_cylinder_is_the_shortest_path),
      cmocka_unit_test(test_path_wrap_cylinder_quadrant_forces_the_side),
      cmocka_unit_test(test_path_wrap_cylinder_no_wrap_cases),
      cmocka_unit_test(test_path_wrap_sphere_geodesic),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
