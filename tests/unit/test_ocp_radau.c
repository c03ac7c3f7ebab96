/* test_ocp_radau.c: computed Radau collocation coefficients against FORMULATION.md section 4
 * and against the exactness properties that define them, for degrees 1..5. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "hypoload/ocp.h"

static void near(double a, double b, double tol) {
  if (!(fabs(a - b) <= tol * fmax(1.0, fabs(b)))) fail_msg("%.17g vs %.17g (tol %g)", a, b, tol);
}

/* The printed table of FORMULATION.md section 4 (degree 3). */
static void test_radau_degree3_matches_formulation_table(void **state) {
  double tau[4], C[16], D[4], B[4];
  assert_int_equal(ocp_radau(3, tau, C, D, B), 0);
  const double tau_ref[4] = {0, 0.1550510257216822, 0.6449489742783178, 1};
  const double C_ref[4][4] = {
      {-9, -4.1393876913398140, 1.7393876913398136, -3},
      {10.0488093998274159, 3.2247448713915889, -3.5678400846904057, 5.5319726474218083},
      {-1.3821427331607490, 1.1678400846904056, 0.7752551286084109, -7.5319726474218083},
      {1.0 / 3, -0.2531972647421808, 1.0531972647421808, 5}};
  const double B_ref[4] = {0, 0.3764030627004673, 0.5124858261884216, 0.1111111111111111};
  near(tau[1], (4 - sqrt(6)) / 10, 1e-15);
  near(tau[2], (4 + sqrt(6)) / 10, 1e-15);
  for (int r = 0; r < 4; r++) {
    near(tau[r], tau_ref[r], 1e-14);
    near(B[r], B_ref[r], 1e-14);
    near(D[r], r == 3 ? 1 : 0, 0);
    for (int j = 0; j < 4; j++) near(C[r * 4 + j], C_ref[r][j], 1e-14);
  }
  near(B[1], (16 - sqrt(6)) / 36, 1e-15);
  near(B[2], (16 + sqrt(6)) / 36, 1e-15);
  near(B[3], 1.0 / 9, 1e-15);
}

/* For every degree: derivative coefficients exact on polynomials of degree <= d, quadrature
 * exact to degree 2d - 2 (Radau), B[0] = 0 for d >= 2 (tau_0 is then not a quadrature node),
 * D picks tau_d = 1. */
static void test_radau_all_degrees_exactness(void **state) {
  for (int d = 1; d <= OCP_MAX_DEGREE; d++) {
    int n = d + 1;
    double tau[6], C[36], D[6], B[6];
    assert_int_equal(ocp_radau(d, tau, C, D, B), 0);
    near(tau[0], 0, 0);
    near(tau[d], 1, 0);
    for (int r = 1; r < n; r++) assert_true(tau[r] > tau[r - 1]);
    if (d >= 2) near(B[0], 0, 1e-14); /* d = 1: B = (1/2, 1/2), the trapezoidal rule */
    for (int q = 0; q <= d; q++)
      for (int j = 0; j < n; j++) {
        double s = 0;
        for (int r = 0; r < n; r++) s += C[r * n + j] * pow(tau[r], q);
        near(s, q == 0 ? 0 : q * pow(tau[j], q - 1), 1e-13);
      }
    for (int q = 0; q <= (d >= 2 ? 2 * d - 2 : 1); q++) {
      double s = 0;
      for (int r = 0; r < n; r++) s += B[r] * pow(tau[r], q);
      near(s, 1.0 / (q + 1), 1e-14);
    }
    double l[6];
    ocp_radau_basis(d, tau, 0.37, l);
    double s = 0, sx = 0;
    for (int r = 0; r < n; r++) {
      s += l[r];
      sx += l[r] * tau[r];
    }
    near(s, 1, 1e-14);
    near(sx, 0.37, 1e-14);
  }
  double tau[3];
  assert_int_equal(ocp_radau(2, tau, NULL, NULL, NULL), 0);
  near(tau[1], 1.0 / 3, 1e-15); /* degree 2: the points 0, 1/3, 1 */
  assert_int_equal(ocp_radau(0, tau, NULL, NULL, NULL), -1);
  assert_int_equal(ocp_radau(6, tau, NULL, NULL, NULL), -1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_radau_degree3_matches_formulation_table),
      cmocka_unit_test(test_radau_all_degrees_exactness),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
