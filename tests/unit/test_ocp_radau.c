/* test_ocp_radau.c: computed Radau collocation coefficients against FORMULATION.md section 4
 * and against the exactness properties that define them, for degrees 1..5; the layout
 * (ocp_layout_*) against the NLP the transcription builds. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/error.h"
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
  assert_int_equal(ocp_radau(0, tau, NULL, NULL, NULL), HL_ERR_INPUT);
  assert_int_equal(ocp_radau(6, tau, NULL, NULL, NULL), HL_ERR_INPUT);
}

/* Every variable and row the layout names is the one the transcription built: bounds of each
 * variable kind land where the layout says, each row evaluates the residual of the place the
 * layout gives it (path and boundary expressions, collocation with the Radau coefficients,
 * continuity), and nlp_describe_row names the same block, component and interval. Unscaled,
 * free final time, so every kind of variable and row is present. */
static void test_layout_matches_transcription(void **state) {
  enum { NX = 2, NU = 2, NP = 1, N = 3, D = 3 };
  SxGraph *g = sx_graph_new();
  HlError e = {0};
  const char *xn[] = {"a", "b"};
  OcpProblem *O = ocp_new(g, NX, NU, NP, 0, xn, NULL, &e);
  assert_non_null(O);
  OcpLayout L;
  assert_int_equal(ocp_layout_of(O, &L), HL_ERR_INPUT); /* not transcribed yet */
  const OcpSyms *S = ocp_sym(O);
  Sx f[NX] = {S->u[0], S->u[1]};
  assert_int_equal(ocp_set_dynamics_explicit(O, f), HL_OK);
  Sx path[2] = {sx_add(S->x[0], sx_mulc(S->u[1], 10)), sx_add(S->p[0], S->x[1])};
  double plb[2] = {-5, -6}, pub[2] = {5, 6};
  assert_int_equal(ocp_add_path(O, 2, path, plb, pub, NULL, "pc"), HL_OK);
  Sx bnd = sx_add(sx_sub(S->xf[0], S->x0[0]), S->tf);
  double blb = -7, bub = 7;
  assert_int_equal(ocp_add_boundary(O, 1, &bnd, &blb, &bub, "e"), HL_OK);
  assert_int_equal(ocp_set_lagrange(O, sx_sq(S->u[0]), OCP_QUAD_RADAU), HL_OK);
  assert_int_equal(ocp_set_free_time(O, 0, 1.5, 1, 2), HL_OK);
  double xl[NX] = {-11, -12}, xu[NX] = {11, 12}, x0l[NX] = {-21, -22}, x0u[NX] = {21, 22};
  double xfl[NX] = {-31, -32}, xfu[NX] = {31, 32}, ul[NU] = {-41, -42}, uu[NU] = {41, 42};
  double pl[NP] = {-51}, pu[NP] = {51};
  assert_int_equal(ocp_bound_x(O, xl, xu), HL_OK);
  assert_int_equal(ocp_bound_x0(O, x0l, x0u), HL_OK);
  assert_int_equal(ocp_bound_xf(O, xfl, xfu), HL_OK);
  assert_int_equal(ocp_bound_u(O, ul, uu), HL_OK);
  assert_int_equal(ocp_bound_p(O, pl, pu), HL_OK);
  assert_int_equal(ocp_set_scaling(O, 0, NULL, NULL, NULL, 1), HL_OK);
  assert_int_equal(ocp_transcribe(O, N, D), HL_OK);
  assert_int_equal(ocp_layout_of(O, &L), HL_OK);
  NlpProblem *P = ocp_nlp(O);
  int n = nlp_n(P), m = nlp_m(P);
  assert_int_equal(ocp_layout_n_vars(&L), n);
  assert_int_equal(ocp_layout_n_interval_rows(&L) + 1, m);
  /* variables: each index once, the forward functions invert ocp_layout_var, bounds by kind */
  const double *zl = nlp_zl(P), *zu = nlp_zu(P);
  for (int z = 0; z < n; z++) {
    OcpPlace at;
    assert_int_equal(ocp_layout_var(&L, z, &at), HL_OK);
    double lo, hi;
    switch (at.kind) {
    case OCP_VAR_X:
      assert_int_equal(ocp_layout_x(&L, at.k, at.j) + at.i, z);
      lo = at.k == 0 && at.j == 0 ? x0l[at.i] : at.k == N ? xfl[at.i] : xl[at.i];
      hi = at.k == 0 && at.j == 0 ? x0u[at.i] : at.k == N ? xfu[at.i] : xu[at.i];
      break;
    case OCP_VAR_U:
      assert_int_equal(ocp_layout_u(&L, at.k) + at.i, z);
      assert_int_equal(ocp_control_index(O, at.k, at.i), z);
      lo = ul[at.i], hi = uu[at.i];
      break;
    case OCP_VAR_P:
      assert_int_equal(ocp_layout_p(&L) + at.i, z);
      lo = pl[at.i], hi = pu[at.i];
      break;
    default:
      assert_int_equal(at.kind, OCP_VAR_TF);
      assert_int_equal(ocp_layout_tf(&L), z);
      lo = 1, hi = 2;
    }
    near(zl[z], lo, 0);
    near(zu[z], hi, 0);
  }
  OcpPlace none = {-1, -1, -1, -1};
  assert_int_equal(ocp_layout_var(&L, n, &none), HL_ERR_INPUT);
  assert_int_equal(none.kind, -1);
  /* rows: the residual at a point z with distinct entries, from the places the layout gives */
  double z[256], gv[256], C[(D + 1) * (D + 1)];
  assert_true(n <= 256 && m <= 256);
  for (int i = 0; i < n; i++) z[i] = 0.5 + 0.37 * i - 0.01 * i * (i % 5);
  z[ocp_layout_tf(&L)] = 1.8;
  assert_int_equal(nlp_eval_g(P, z, gv), 0);
  assert_int_equal(ocp_radau(D, NULL, C, NULL, NULL), 0);
  double h = z[ocp_layout_tf(&L)] / N, pv = z[ocp_layout_p(&L)];
  const double *gl = nlp_gl(P), *gu = nlp_gu(P);
  for (int r = 0; r < m; r++) {
    OcpPlace at;
    assert_int_equal(ocp_layout_row(&L, r, 1, &at), HL_OK);
    char want[160], got[160];
    double res = 0;
    switch (at.kind) {
    case OCP_ROW_PATH: {
      assert_int_equal(ocp_layout_path_row(&L, at.k, at.i), r);
      int x = ocp_layout_x(&L, at.k, 0), u = ocp_layout_u(&L, at.k);
      res = at.i == 0 ? z[x] + 10 * z[u + 1] : pv + z[x + 1];
      near(gl[r], plb[at.i], 0);
      near(gu[r], pub[at.i], 0);
      snprintf(want, sizeof want, "constraint 'path' output 'pc[%d]' at node %d", at.i, at.k);
      break;
    }
    case OCP_ROW_COLLOCATION: {
      assert_int_equal(ocp_layout_collocation_row(&L, at.k, at.j) + at.i, r);
      res = h * z[ocp_layout_u(&L, at.k) + at.i];
      for (int q = 0; q <= D; q++) res -= C[q * (D + 1) + at.j] * z[ocp_layout_x(&L, at.k, q) + at.i];
      snprintf(want, sizeof want, "constraint 'collocation' output '%s' at node %d", xn[at.i], at.k);
      break;
    }
    case OCP_ROW_CONTINUITY:
      assert_int_equal(ocp_layout_continuity_row(&L, at.k) + at.i, r);
      res = z[ocp_layout_x(&L, at.k + 1, 0) + at.i] - z[ocp_layout_x(&L, at.k, D) + at.i];
      snprintf(want, sizeof want, "constraint 'continuity' output '%s' at node %d", xn[at.i], at.k);
      break;
    default:
      assert_int_equal(at.kind, OCP_ROW_BOUNDARY);
      assert_int_equal(ocp_layout_boundary_row(&L, at.i), r);
      res = z[ocp_layout_x(&L, N, 0)] - z[ocp_layout_x(&L, 0, 0)] + z[ocp_layout_tf(&L)];
      near(gl[r], blb, 0);
      near(gu[r], bub, 0);
      snprintf(want, sizeof want, "constraint 'boundary' output 'e[0]'");
    }
    near(gv[r], res, 1e-12);
    nlp_describe_row(P, r, got, sizeof got);
    assert_string_equal(got, want);
  }
  assert_int_equal(ocp_layout_row(&L, m, 1, &none), HL_ERR_INPUT);
  ocp_free(O);
  sx_graph_free(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_radau_degree3_matches_formulation_table),
      cmocka_unit_test(test_radau_all_degrees_exactness),
      cmocka_unit_test(test_layout_matches_transcription),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
