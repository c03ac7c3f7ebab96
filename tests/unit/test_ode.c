/* test_ode.c: the CVODES wrapper on ODEs with analytic solutions, events and failures. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/ode.h"

static int decay(double t, const double *y, double *yd, void *ud) {
  yd[0] = -*(double *)ud * y[0];
  return 0;
}

static void test_ode_decay_matches_exponential(void **state) {
  double k = 3.0, y0 = 2.0, t, y;
  OdeSpec sp = {.n = 1, .rhs = decay, .ud = &k, .rtol = 1e-11, .atol = 1e-13};
  HlError err = {0};
  OdeSolver *s = ode_new(&sp, 0, &y0, &err);
  assert_non_null(s);
  for (int i = 1; i <= 10; i++) {
    assert_int_equal(ode_advance(s, 0.2 * i, &t, &y), ODE_OK);
    assert_true(fabs(t - 0.2 * i) < 1e-15);
    assert_true(fabs(y - 2 * exp(-3 * t)) < 1e-8 * 2 * exp(-3 * t));
  }
  assert_true(ode_steps(s) > 10 && ode_rhs_evals(s) > ode_steps(s));
  ode_free(s);
}

/* y'' = -w^2 y as a first-order system, with and without the exact Jacobian, BDF and Adams. */
static int osc(double t, const double *y, double *yd, void *ud) {
  double w = *(double *)ud;
  yd[0] = y[1];
  yd[1] = -w * w * y[0];
  return 0;
}
static int osc_jac(double t, const double *y, double *J, void *ud) {
  double w = *(double *)ud;
  J[1 * 2 + 0] = 1;      /* d f0 / d y1 */
  J[0 * 2 + 1] = -w * w; /* d f1 / d y0 */
  return 0;
}

static void test_ode_oscillator_all_methods(void **state) {
  double w = 2.0;
  for (int variant = 0; variant < 3; variant++) {
    double y0[2] = {1, 0}, y[2], t;
    OdeSpec sp = {.n = 2, .rhs = osc, .ud = &w, .rtol = 1e-11, .atol = 1e-12};
    if (variant == 1) sp.jac = osc_jac;
    if (variant == 2) sp.method = ODE_ADAMS;
    HlError err = {0};
    OdeSolver *s = ode_new(&sp, 0, y0, &err);
    assert_non_null(s);
    assert_int_equal(ode_advance(s, 5.0, &t, y), ODE_OK);
    assert_true(fabs(y[0] - cos(10.0)) < 1e-8);
    assert_true(fabs(y[1] + 2 * sin(10.0)) < 1e-8);
    /* dense output inside the last step */
    double ym[2];
    assert_int_equal(ode_dense(s, t, ym), ODE_OK);
    assert_true(fabs(ym[0] - y[0]) < 1e-14);
    assert_int_equal(ode_dense(s, -1.0, ym), ODE_BAD_INPUT);
    ode_free(s);
  }
}

/* A ball dropped from height h hits y = 0 at t = sqrt(2h/g); only falling crossings count. */
static int ball(double t, const double *y, double *yd, void *ud) {
  yd[0] = y[1];
  yd[1] = -9.81;
  return 0;
}
static int ball_root(double t, const double *y, double *g, void *ud) {
  g[0] = y[0];
  g[1] = y[0] - 0.5; /* passes 0.5 m on the way down */
  return 0;
}

static void test_ode_root_finding_stops_at_events(void **state) {
  double y0[2] = {2.0, 0}, y[2], t;
  int dir[2] = {-1, -1}, flags[2];
  OdeSpec sp = {.n = 2, .rhs = ball, .n_roots = 2, .roots = ball_root, .root_dir = dir,
                .rtol = 1e-10, .atol = 1e-12};
  HlError err = {0};
  OdeSolver *s = ode_new(&sp, 0, y0, &err);
  assert_non_null(s);
  assert_int_equal(ode_advance(s, 10, &t, y), ODE_ROOT);
  assert_int_equal(ode_roots(s, flags), 0);
  assert_int_equal(flags[0], 0);
  assert_int_equal(flags[1], -1);
  assert_true(fabs(t - sqrt(2 * 1.5 / 9.81)) < 1e-8);
  assert_int_equal(ode_advance(s, 10, &t, y), ODE_ROOT);
  ode_roots(s, flags);
  assert_int_equal(flags[0], -1);
  assert_true(fabs(t - sqrt(2 * 2.0 / 9.81)) < 1e-8);
  assert_true(fabs(y[0]) < 1e-8);
  /* restart: the same events again */
  assert_int_equal(ode_reinit(s, 0, y0), ODE_OK);
  assert_int_equal(ode_advance(s, 10, &t, y), ODE_ROOT);
  assert_true(fabs(t - sqrt(2 * 1.5 / 9.81)) < 1e-8);
  ode_free(s);
}

/* Zero crossings of cos(w t) rising and falling: t = (k + 1/2) pi / w. */
static int osc_root(double t, const double *y, double *g, void *ud) {
  g[0] = y[0];
  return 0;
}
static void test_ode_root_both_directions(void **state) {
  double w = 3.0, y0[2] = {1, 0}, y[2], t;
  OdeSpec sp = {.n = 2, .rhs = osc, .jac = osc_jac, .ud = &w, .n_roots = 1,
                .roots = osc_root, .rtol = 1e-10, .atol = 1e-12};
  HlError err = {0};
  OdeSolver *s = ode_new(&sp, 0, y0, &err);
  int k = 0, flag;
  while (ode_advance(s, 4.0, &t, y) == ODE_ROOT) {
    ode_roots(s, &flag);
    assert_int_equal(flag, k % 2 ? 1 : -1);
    assert_true(fabs(t - (k + 0.5) * M_PI / w) < 1e-7);
    k++;
  }
  assert_int_equal(k, 4); /* 0.52, 1.57, 2.62, 3.67 before t = 4 */
  assert_true(fabs(t - 4.0) < 1e-15);
  ode_free(s);
}

static int bad_rhs(double t, const double *y, double *yd, void *ud) {
  yd[0] = 1;
  return t > 0.5 ? -1 : 0;
}

static void test_ode_failures_are_reported_not_printed(void **state) {
  HlError err = {0};
  double y0 = 0, y, t;
  OdeSpec bad = {.n = 0, .rhs = decay};
  assert_null(ode_new(&bad, 0, &y0, &err));
  assert_non_null(strstr(err.msg, "invalid problem"));
  double nan0 = NAN;
  OdeSpec sp = {.n = 1, .rhs = bad_rhs};
  assert_null(ode_new(&sp, 0, &nan0, &err));
  assert_non_null(strstr(err.msg, "y0[0] is not finite"));
  OdeSolver *s = ode_new(&sp, 0, &y0, &err);
  assert_non_null(s);
  int rc = ode_advance(s, 1.0, &t, &y);
  assert_int_equal(rc, ODE_RHS_FAIL);
  assert_non_null(strstr(ode_message(s), "right-hand side failed at t = "));
  ode_free(s);
  /* too many steps */
  double k = 1.0;
  OdeSpec sp2 = {.n = 1, .rhs = decay, .ud = &k, .max_steps = 3};
  y0 = 1;
  s = ode_new(&sp2, 0, &y0, &err);
  assert_int_equal(ode_advance(s, 100.0, &t, &y), ODE_TOO_MUCH_WORK);
  assert_non_null(strstr(ode_message(s), "too many steps"));
  ode_free(s);
  assert_null(ode_free(NULL));
}

/* Logistic growth y' = r y (1 - y/K) from expressions, with its Jacobian from the graph and an
 * event at y = K/2: t* = ln((K - y0) / y0) / r; the solution matches the closed form. */
static void test_ode_sx_logistic_with_event(void **state) {
  SxGraph *g = sx_graph_new();
  Sx t = sx_sym(g, "t"), y = sx_sym(g, "y"), p[2];
  sx_sym_vec(g, "p", 2, p); /* r, K */
  Sx f = sx_mul(sx_mul(p[0], y), sx_csub(1, sx_div(y, p[1])));
  Sx root = sx_sub(y, sx_mulc(p[1], 0.5));
  HlError err = {0};
  OdeSx *os = ode_sx_new(t, 1, &y, &f, 2, p, 1, &root, &err);
  assert_non_null(os);
  sx_graph_free(g);
  double *pv = ode_sx_params(os);
  pv[0] = 1.5;
  pv[1] = 10;
  OdeSpec sp = {.rtol = 1e-11, .atol = 1e-12};
  ode_sx_spec(os, &sp);
  double J = 0, yq = 3.0;
  assert_int_equal(sp.jac(0, &yq, &J, sp.ud), 0);
  assert_true(fabs(J - 1.5 * (1 - 2 * 3.0 / 10)) < 1e-15);
  double y0 = 0.5, yv, tv;
  OdeSolver *s = ode_new(&sp, 0, &y0, &err);
  assert_non_null(s);
  assert_int_equal(ode_advance(s, 10, &tv, &yv), ODE_ROOT);
  assert_true(fabs(tv - log((10 - 0.5) / 0.5) / 1.5) < 1e-8);
  assert_int_equal(ode_advance(s, 3, &tv, &yv), ODE_OK);
  double exact = 10 / (1 + (10 / 0.5 - 1) * exp(-1.5 * 3));
  assert_true(fabs(yv - exact) < 1e-8);
  ode_free(s);
  ode_sx_free(os);
  /* an expression on a symbol that is not an input is reported */
  g = sx_graph_new();
  t = sx_sym(g, "t");
  y = sx_sym(g, "y");
  Sx q = sx_sym(g, "q");
  Sx f2 = sx_mul(y, q);
  assert_null(ode_sx_new(t, 1, &y, &f2, 0, NULL, 0, NULL, &err));
  assert_non_null(strstr(err.msg, "ode: right-hand side from expressions"));
  sx_graph_free(g);
}

/* Heat equation u_t = k u_xx on (0, 1), n interior points, zero boundaries, from expressions:
 * the sparse (tridiagonal) Jacobian drives KLU. From the first eigenvector sin(pi i h) the exact
 * semi-discrete solution decays as exp(lambda t), lambda = -(4k/h^2) sin^2(pi h / 2); KLU and
 * the dense solver agree with it (and with each other). */
static void test_ode_klu_heat_equation(void **state) {
  enum { n = 60 };
  double k = 0.1, hx = 1.0 / (n + 1);
  SxGraph *g = sx_graph_new();
  Sx t = sx_sym(g, "t"), y[n], f[n];
  sx_sym_vec(g, "u", n, y);
  for (int i = 0; i < n; i++) {
    Sx l = i > 0 ? y[i - 1] : sx_num(g, 0), r = i + 1 < n ? y[i + 1] : sx_num(g, 0);
    f[i] = sx_mulc(sx_add(sx_sub(l, sx_mulc(y[i], 2)), r), k / (hx * hx));
  }
  HlError err = {0};
  OdeSx *os = ode_sx_new(t, n, y, f, 0, NULL, 0, NULL, &err);
  assert_non_null(os);
  sx_graph_free(g);
  double lam = -(4 * k / (hx * hx)) * pow(sin(M_PI * hx / 2), 2), res[2][n];
  for (int variant = 0; variant < 2; variant++) {
    OdeSpec sp = {.rtol = 1e-10, .atol = 1e-12};
    ode_sx_spec(os, &sp);
    assert_int_equal(sp.jac_nnz, 3 * n - 2);
    sp.linsol = variant ? ODE_KLU : ODE_DENSE;
    double y0[n], tv;
    for (int i = 0; i < n; i++) y0[i] = sin(M_PI * (i + 1) * hx);
    OdeSolver *s = ode_new(&sp, 0, y0, &err);
    assert_non_null(s);
    assert_int_equal(ode_advance(s, 2.0, &tv, res[variant]), ODE_OK);
    for (int i = 0; i < n; i++)
      assert_true(fabs(res[variant][i] - y0[i] * exp(lam * 2.0)) < 1e-8);
    ode_free(s);
  }
  for (int i = 0; i < n; i++) assert_true(fabs(res[0][i] - res[1][i]) < 1e-9);
  /* KLU without a pattern is refused */
  OdeSpec bad = {.n = n, .rhs = decay, .linsol = ODE_KLU};
  double y0[n] = {0};
  assert_null(ode_new(&bad, 0, y0, &err));
  assert_non_null(strstr(err.msg, "KLU needs BDF and a sparse Jacobian"));
  ode_sx_free(os);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ode_decay_matches_exponential),
      cmocka_unit_test(test_ode_oscillator_all_methods),
      cmocka_unit_test(test_ode_root_finding_stops_at_events),
      cmocka_unit_test(test_ode_root_both_directions),
      cmocka_unit_test(test_ode_failures_are_reported_not_printed),
      cmocka_unit_test(test_ode_sx_logistic_with_event),
      cmocka_unit_test(test_ode_klu_heat_equation),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
