/* test_path_ellipsoid.c: wrapping over an ellipsoid — a sphere-shaped ellipsoid gives the
 * sphere's geodesic, a symmetric planar case equals an independent taut-string (convex hull)
 * length, tangency, quadrant side, no-wrap cases and smoothness of the length. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/path.h"

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

static double seg(const double *a, const double *b) {
  return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

static void test_path_ellipsoid_with_equal_axes_is_the_sphere(void **state) {
  (void)state;
  double p1[3] = {-0.08, 0.01, 0.02}, p2[3] = {0.07, 0.015, -0.01}, r1[3], r2[3], wl;
  double s1[3], s2[3], sl;
  for (int method = 0; method < 3; method++) {
    PathEllipsoid e = {.dim = {0.02, 0.02, 0.02}, .axis = 0, .sign = 0, .method = method};
    PathSphere s = {.radius = 0.02, .axis = 0, .sign = 0};
    assert_int_equal(path_wrap_ellipsoid(&e, p1, p2, r1, r2, &wl), PATH_WRAP_MANDATORY);
    assert_int_equal(path_wrap_sphere(&s, p1, p2, s1, s2, &sl), PATH_WRAP_MANDATORY);
    NEAR(seg(p1, r1) + wl + seg(r2, p2), seg(p1, s1) + sl + seg(s2, p2), 1e-12);
    NEAR(wl, sl, 1e-12);
    NEAR(seg(r1, s1), 0.0, 1e-9);
    NEAR(seg(r2, s2), 0.0, 1e-9);
  }
}

/* Taut string around the upper (y > 0) side of the ellipse (x/a)^2 + (y/b)^2 = 1 in z = 0 from
 * p1 to p2: the upper convex hull of both ends and a fine sampling of the ellipse. */
static double hull_path(double a, double b, const double *p1, const double *p2) {
  enum { N = 200000 };
  double *x = malloc(sizeof(double) * (N + 2)), *y = malloc(sizeof(double) * (N + 2));
  int n = 0;
  x[n] = p1[0], y[n++] = p1[1];
  for (int i = 0; i < N; i++) { /* x increasing along the upper half */
    double t = M_PI - M_PI * (i + 0.5) / N;
    x[n] = a * cos(t), y[n++] = b * sin(t);
  }
  x[n] = p2[0], y[n++] = p2[1];
  int *h = malloc(sizeof(int) * (size_t)n), m = 0;
  for (int i = 0; i < n; i++) {
    while (m >= 2) {
      int o = h[m - 2], q = h[m - 1];
      double cr = (x[q] - x[o]) * (y[i] - y[o]) - (y[q] - y[o]) * (x[i] - x[o]);
      if (cr >= 0) m--; /* keep only right turns: the upper hull */
      else break;
    }
    h[m++] = i;
  }
  double len = 0;
  for (int i = 0; i + 1 < m; i++) len += hypot(x[h[i + 1]] - x[h[i]], y[h[i + 1]] - y[h[i]]);
  free(x), free(y), free(h);
  return len;
}

static void test_path_ellipsoid_planar_case_is_the_taut_string(void **state) {
  (void)state;
  /* symmetric about z = 0, so the wrapping plane is z = 0; the line cuts the upper part */
  const double a = 0.035, b = 0.02;
  PathEllipsoid e = {.dim = {a, b, 0.02}, .axis = 1, .sign = 1, .method = PATH_ELLIPSOID_HYBRID};
  double p1[3] = {-0.09, 0.012, 0}, p2[3] = {0.07, 0.016, 0}, r1[3], r2[3], wl;
  assert_int_equal(path_wrap_ellipsoid(&e, p1, p2, r1, r2, &wl), PATH_WRAP_MANDATORY);
  NEAR(r1[2], 0.0, 1e-15);
  NEAR(r2[2], 0.0, 1e-15);
  assert_true(r1[1] > 0 && r2[1] > 0);
  double total = seg(p1, r1) + wl + seg(r2, p2);
  double ref = hull_path(a, b, p1, p2);
  NEAR(total, ref, 2e-9);
  /* on the surface, and tangent: the normal at r1 is perpendicular to r1 - p1 */
  NEAR(pow(r1[0] / a, 2) + pow(r1[1] / b, 2), 1.0, 1e-12);
  NEAR((r1[0] - p1[0]) * r1[0] / (a * a) + (r1[1] - p1[1]) * r1[1] / (b * b), 0.0, 1e-12);
  NEAR((r2[0] - p2[0]) * r2[0] / (a * a) + (r2[1] - p2[1]) * r2[1] / (b * b), 0.0, 1e-12);
  /* quadrant -y: the path is sent round the lower side */
  e.sign = -1;
  assert_int_equal(path_wrap_ellipsoid(&e, p1, p2, r1, r2, &wl), PATH_WRAP_MANDATORY);
  assert_true(r1[1] < 0 && r2[1] < 0);
  assert_true(seg(p1, r1) + wl + seg(r2, p2) > ref + 1e-4); /* longer than over the top */
}

static void test_path_ellipsoid_no_wrap_and_inside(void **state) {
  (void)state;
  PathEllipsoid e = {.dim = {0.03, 0.02, 0.025}, .axis = 0, .sign = 0, .method = 0};
  double r1[3], r2[3], wl;
  /* misses */
  assert_int_equal(path_wrap_ellipsoid(&e, (double[]){-0.1, 0.03, 0}, (double[]){0.1, 0.025, 0}, r1, r2, &wl), PATH_WRAP_NONE);
  /* the line would cut it, but beyond the segment's end */
  assert_int_equal(path_wrap_ellipsoid(&e, (double[]){-0.2, 0.005, 0}, (double[]){-0.05, 0.005, 0}, r1, r2, &wl), PATH_WRAP_NONE);
  /* an end inside */
  assert_int_equal(path_wrap_ellipsoid(&e, (double[]){0.01, 0, 0}, (double[]){0.1, 0.02, 0}, r1, r2, &wl), PATH_WRAP_INSIDE);
  NEAR(wl, 0.0, 0);
}

/* The length is smooth in the end points: second differences of the total path stay small
 * over a sweep through general 3-D poses (no jumps from the tangent-point solution). */
static void test_path_ellipsoid_length_is_smooth(void **state) {
  (void)state;
  PathEllipsoid e = {.dim = {0.035, 0.02, 0.02}, .axis = 2, .sign = 1, .method = 0};
  double prev2 = NAN, prev1 = NAN, worst = 0;
  int wrapped = 0;
  for (int i = 0; i <= 400; i++) {
    double s = -0.3 + 0.6 * i / 400.0;
    double p1[3] = {-0.08, 0.01 + 0.02 * s, 0.03 * s + 0.004}, p2[3] = {0.06, 0.008, 0.01 - 0.02 * s};
    double r1[3], r2[3], wl, l;
    int st = path_wrap_ellipsoid(&e, p1, p2, r1, r2, &wl);
    l = st == PATH_WRAP_MANDATORY ? seg(p1, r1) + wl + seg(r2, p2) : seg(p1, p2);
    wrapped += st == PATH_WRAP_MANDATORY;
    if (st == PATH_WRAP_MANDATORY && isfinite(prev2)) {
      double d2 = fabs(l - 2 * prev1 + prev2);
      if (d2 > worst) worst = d2;
    }
    prev2 = st == PATH_WRAP_MANDATORY ? prev1 : NAN;
    prev1 = st == PATH_WRAP_MANDATORY ? l : NAN;
  }
  assert_true(wrapped > 100);
  /* step 1.5e-3 in s: a smooth length has second differences of order 1e-7 m */
  assert_true(worst < 1e-6);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_path_ellipsoid_with_equal_axes_is_the_sphere),
      cmocka_unit_test(test_path_ellipsoid_planar_case_is_the_taut_string),
      cmocka_unit_test(test_path_ellipsoid_no_wrap_and_inside),
      cmocka_unit_test(test_path_ellipsoid_length_is_smooth),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
