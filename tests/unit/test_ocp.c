/* test_ocp.c: optimal control problems with known analytic optima, transcribed by Radau
 * collocation and solved with IPOPT; forward-simulation check with CVODES; scaling. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/ocp.h"

static NlpOption tight[] = {{"tol", "1e-12"}, {"max_iter", "500"}};
static NlpSolveOptions tight_opt = {.options = tight, .n_options = 2};

typedef struct {
  SxGraph *g;
  OcpProblem *O;
  double *z;
  OcpSolution sol;
} Run;

static void run_free(Run *r) {
  ocp_solution_free(&r->sol);
  hl_free(r->z);
  ocp_free(r->O);
  sx_graph_free(r->g);
}

static void transcribe_and_solve(Run *r, int N, int d, int nt, const double *t, const double *x,
                                 const double *u) {
  assert_int_equal(ocp_transcribe(r->O, N, d), 0);
  r->z = hl_malloc(sizeof(double) * (size_t)nlp_n(ocp_nlp(r->O)));
  assert_int_equal(ocp_guess(r->O, nt, t, x, u, NULL, r->z), 0);
  int st = ocp_solve(r->O, r->z, &tight_opt, &r->sol);
  if (st != NLP_CONVERGED) fail_msg("solve: %s", r->sol.nlp.message);
}

/* ---- double integrator, minimum energy ---------------------------------------------------
 * p' = v, v' = u, (p, v)(0) = (0, 0), (p, v)(1) = (1, 0), min int u^2. Continuous optimum
 * u = 6 - 12 t, J = 12. With u piecewise constant on N intervals the best one has
 * J_N = 12 / (1 - 1/N^2) (the Gram-matrix argument: the constraints are <1, u> = 0 and
 * <1 - t, u> = 1, and ||P(1-t)||^2 = 1/3 - h^2/12 on step functions); Radau of degree >= 2
 * integrates piecewise-constant accelerations exactly, so the NLP optimum is J_N. */
static void di_problem(Run *r, int implicit, OcpQuadrature q) {
  HlError err = {0};
  r->g = sx_graph_new();
  const char *xn[] = {"p", "v"};
  r->O = ocp_new(r->g, 2, 1, 0, 0, xn, NULL, &err);
  assert_non_null(r->O);
  const OcpSyms *S = ocp_sym(r->O);
  if (implicit) {
    Sx F[2] = {sx_sub(S->xdot[0], S->x[1]), sx_sub(S->xdot[1], S->u[0])};
    assert_int_equal(ocp_set_dynamics_implicit(r->O, F), 0);
  } else {
    Sx f[2] = {S->x[1], S->u[0]};
    assert_int_equal(ocp_set_dynamics_explicit(r->O, f), 0);
  }
  assert_int_equal(ocp_set_lagrange(r->O, sx_sq(S->u[0]), q), 0);
  double x0[2] = {0, 0}, xf[2] = {1, 0};
  ocp_bound_x0(r->O, x0, x0);
  ocp_bound_xf(r->O, xf, xf);
  ocp_set_time(r->O, 0, 1);
}

static void test_ocp_double_integrator_exact_discrete_optimum(void **state) {
  for (int variant = 0; variant < 3; variant++) {
    Run r = {0};
    di_problem(&r, variant == 1, variant == 2 ? OCP_QUAD_MESH : OCP_QUAD_RADAU);
    int N = 20;
    transcribe_and_solve(&r, N, 3, 0, NULL, NULL, NULL);
    double JN = 12 / (1 - 1.0 / (N * N));
    if (fabs(r.sol.obj - JN) > 1e-8) fail_msg("variant %d: J = %.12g, expected %.12g", variant, r.sol.obj, JN);
    /* interpolation reproduces the exact piecewise-quadratic position of the solved u */
    double p = 0, v = 0, h = 1.0 / N;
    for (int k = 0; k < N; k++) {
      double u = r.sol.u[k];
      for (int s = 1; s <= 4; s++) {
        double dt = s * h / 4, xq[2];
        ocp_solution_x(&r.sol, k * h + dt, xq);
        assert_true(fabs(xq[0] - (p + v * dt + 0.5 * u * dt * dt)) < 1e-8);
        assert_true(fabs(xq[1] - (v + u * dt)) < 1e-8);
      }
      p += v * h + 0.5 * u * h * h;
      v += u * h;
    }
    double uq;
    ocp_solution_u(&r.sol, 1.0, &uq);
    assert_true(uq == r.sol.u[N - 1]);
    run_free(&r);
  }
}

/* Observed order of the cost error against the continuous optimum J = 12 as N doubles
 * (10, 20, 40): 2.00 (piecewise-constant controls, e_N = 12/(N^2 - 1) exactly). */
static void test_ocp_double_integrator_converges_second_order(void **state) {
  double e[3];
  int Ns[3] = {10, 20, 40};
  for (int i = 0; i < 3; i++) {
    Run r = {0};
    di_problem(&r, 0, OCP_QUAD_RADAU);
    transcribe_and_solve(&r, Ns[i], 3, 0, NULL, NULL, NULL);
    e[i] = r.sol.obj - 12;
    run_free(&r);
  }
  for (int i = 0; i < 2; i++) {
    double order = log2(e[i] / e[i + 1]);
    if (fabs(order - 2) > 0.05) fail_msg("observed order %.3f", order);
  }
  assert_true(fabs(e[2] - 12.0 / (40 * 40 - 1)) < 1e-8);
}

/* ---- Bryson-Denham: min 1/2 int u^2, x'' = u, x(0) = x(1) = 0, v(0) = 1, v(1) = -1, x <= l.
 * For l = 1/9 (< 1/6) the optimum is J = 4/(9 l) = 4 (Bryson & Ho 1975). Observed order of the
 * cost error as N doubles (30, 60, 120; d = 3): 2.006, 2.002 (errors 1.0e-2, 2.5e-3, 6.3e-4);
 * Richardson extrapolation of the last two is within 1e-6 of 4. */
static double bryson_denham(int N) {
  HlError err = {0};
  Run r = {0};
  r.g = sx_graph_new();
  r.O = ocp_new(r.g, 2, 1, 0, 0, NULL, NULL, &err);
  const OcpSyms *S = ocp_sym(r.O);
  Sx f[2] = {S->x[1], S->u[0]};
  ocp_set_dynamics_explicit(r.O, f);
  ocp_set_lagrange(r.O, sx_mulc(sx_sq(S->u[0]), 0.5), OCP_QUAD_RADAU);
  double l = 1.0 / 9, x0[2] = {0, 1}, xf[2] = {0, -1}, xlb[2] = {-NLP_INF, -NLP_INF},
         xub[2] = {l, NLP_INF};
  ocp_bound_x(r.O, xlb, xub);
  ocp_bound_x0(r.O, x0, x0);
  ocp_bound_xf(r.O, xf, xf);
  ocp_set_time(r.O, 0, 1);
  transcribe_and_solve(&r, N, 3, 0, NULL, NULL, NULL);
  double J = r.sol.obj;
  /* the state bound is active in the middle */
  double xm[2];
  ocp_solution_x(&r.sol, 0.5, xm);
  assert_true(xm[0] <= l + 1e-9 && xm[0] > l - 2e-4);
  run_free(&r);
  return J;
}

static void test_ocp_bryson_denham_state_bound(void **state) {
  double J1 = bryson_denham(30), J2 = bryson_denham(60), J3 = bryson_denham(120);
  double e1 = J1 - 4, e2 = J2 - 4, e3 = J3 - 4;
  assert_true(e1 > 0 && e2 > 0 && e3 > 0);
  double o1 = log2(e1 / e2), o2 = log2(e2 / e3);
  if (!(o1 > 1.7 && o2 > 1.7)) fail_msg("observed orders %.3f %.3f (errors %g %g %g)", o1, o2, e1, e2, e3);
  assert_true(e3 < 1e-3);
  double Jr = (4 * J3 - J2) / 3;
  if (!(fabs(Jr - 4) < 2e-6)) fail_msg("extrapolated %.9g", Jr);
}

/* ---- brachistochrone with free final time -------------------------------------------------
 * x' = v sin(th), y' = v cos(th) (y downwards), v' = g cos(th), from rest at the origin to
 * (1, 0.5); min tf. Analytic: the cycloid x = r (phi - sin phi), y = r (1 - cos phi) through
 * the end point, tf = phi_f sqrt(r / g) = 0.56961965 s. Observed order of the tf error as N
 * doubles (10, 20, 40; d = 3): 2.005, 2.001 (errors 7.3e-4, 1.8e-4, 4.6e-5); Richardson
 * extrapolation of the last two is within 1e-6. */
static double cycloid_time(double xf, double yf, double g) {
  double lo = 1e-9, hi = 2 * M_PI - 1e-9, phi = 0;
  for (int i = 0; i < 200; i++) { /* (phi - sin phi) / (1 - cos phi) = xf / yf, increasing */
    phi = 0.5 * (lo + hi);
    if ((phi - sin(phi)) / (1 - cos(phi)) < xf / yf) lo = phi;
    else hi = phi;
  }
  double r = yf / (1 - cos(phi));
  return phi * sqrt(r / g);
}

static double brachistochrone(int N, double *tf_out) {
  HlError err = {0};
  Run r = {0};
  r.g = sx_graph_new();
  r.O = ocp_new(r.g, 3, 1, 0, 0, NULL, NULL, &err);
  const OcpSyms *S = ocp_sym(r.O);
  double g = 9.81;
  Sx v = S->x[2], th = S->u[0];
  Sx f[3] = {sx_mul(v, sx_sin(th)), sx_mul(v, sx_cos(th)), sx_mulc(sx_cos(th), g)};
  ocp_set_dynamics_explicit(r.O, f);
  assert_int_equal(ocp_set_mayer(r.O, S->tf), 0);
  double x0[3] = {0, 0, 0}, xfl[3] = {1, 0.5, -NLP_INF}, xfu[3] = {1, 0.5, NLP_INF};
  double ul = 0, uu = M_PI;
  ocp_bound_x0(r.O, x0, x0);
  ocp_bound_xf(r.O, xfl, xfu);
  ocp_bound_u(r.O, &ul, &uu);
  assert_int_equal(ocp_set_free_time(r.O, 0, 1.0, 0.1, 5), 0);
  /* guess: straight line at constant speed */
  double tg[2] = {0, 1}, xg[6] = {0, 0, 0.5, 1, 0.5, 3}, ug[2] = {1.0, 1.0};
  transcribe_and_solve(&r, N, 3, 2, tg, xg, ug);
  double tf = r.sol.tf;
  *tf_out = tf;
  run_free(&r);
  return tf - cycloid_time(1, 0.5, g);
}

static void test_ocp_brachistochrone_free_final_time(void **state) {
  double tf1, tf2, tf3;
  double e1 = brachistochrone(10, &tf1), e2 = brachistochrone(20, &tf2),
         e3 = brachistochrone(40, &tf3);
  double T = cycloid_time(1, 0.5, 9.81);
  if (!(fabs(e3) < 1e-4)) fail_msg("tf %.10f vs analytic %.10f", tf3, T);
  (void)e1;
  double o = log2(fabs(e2) / fabs(e3));
  if (!(fabs(o - 2) < 0.1)) fail_msg("observed order %.3f (errors %g %g %g)", o, e1, e2, e3);
  double Tr = (4 * tf3 - tf2) / 3;
  if (!(fabs(Tr - T) < 1e-6)) fail_msg("extrapolated %.10f vs %.10f", Tr, T);
}

/* ---- pendulum swing-up, verified by forward simulation ----------------------------------
 * th'' = -(g/l) sin th - c th' + u, from hanging (0, 0) to upright (pi, 0) in 2 s, |u| <= 20,
 * min int u^2. The solution's controls replayed through CVODES from its initial state must
 * reproduce its states to 1e-3 rad at N = 50, d = 3. */
static void test_ocp_pendulum_swing_up_forward_simulation(void **state) {
  HlError err = {0};
  Run r = {0};
  r.g = sx_graph_new();
  const char *xn[] = {"theta", "omega"}, *un[] = {"torque"};
  r.O = ocp_new(r.g, 2, 1, 0, 0, xn, un, &err);
  const OcpSyms *S = ocp_sym(r.O);
  Sx f[2] = {S->x[1], sx_add(sx_sub(sx_mulc(sx_sin(S->x[0]), -9.81), sx_mulc(S->x[1], 0.1)),
                             S->u[0])};
  ocp_set_dynamics_explicit(r.O, f);
  ocp_set_lagrange(r.O, sx_sq(S->u[0]), OCP_QUAD_RADAU);
  double x0[2] = {0, 0}, xf[2] = {M_PI, 0}, ul = -20, uu = 20;
  ocp_bound_x0(r.O, x0, x0);
  ocp_bound_xf(r.O, xf, xf);
  ocp_bound_u(r.O, &ul, &uu);
  ocp_set_time(r.O, 0, 2);
  double tg[2] = {0, 2}, xg[4] = {0, 0, M_PI, 0};
  transcribe_and_solve(&r, 50, 3, 2, tg, xg, NULL);
  double dev;
  assert_int_equal(ocp_verify_explicit(r.O, &r.sol, &dev), 0);
  if (!(dev < 1e-3)) fail_msg("forward-simulation deviation %g rad", dev);
  /* restarted at every mesh point: small too, and each state's worst is at a collocation
   * point k*d + j, j = 1..d (never the start X_00) */
  double ldev[2];
  int at[2];
  assert_int_equal(ocp_verify_local(r.O, &r.sol, ldev, at), 0);
  for (int i = 0; i < 2; i++) {
    assert_true(ldev[i] >= 0 && ldev[i] < 1e-3);
    assert_true(at[i] >= 1 && at[i] <= 50 * 3);
  }
  assert_true(fmax(ldev[0], ldev[1]) > 0); /* a degree-3 polynomial is not the pendulum's solution */
  /* a corrupted collocation state shows up at its point */
  r.sol.x[(5 * 3 + 2) * 2 + 1] += 0.5;
  assert_int_equal(ocp_verify_local(r.O, &r.sol, ldev, at), 0);
  assert_int_equal(at[1], 5 * 3 + 2);
  assert_true(fabs(ldev[1] - 0.5) < 1e-3);
  assert_true(r.sol.nlp.eval_s > 0 && r.sol.nlp.eval_s < r.sol.nlp.wall_s);
  run_free(&r);
}

/* ---- scaling ---------------------------------------------------------------------------
 * The double integrator in badly scaled units (position in mm, velocity in km/s: factors 1e3
 * and 1e-3) with bounds in those units converges in as many iterations as its well-scaled twin,
 * because the bound-derived scale factors map both onto the same NLP. */
static int scaled_di(double ps, double vs, double *J) {
  HlError err = {0};
  Run r = {0};
  r.g = sx_graph_new();
  r.O = ocp_new(r.g, 2, 1, 0, 0, NULL, NULL, &err);
  const OcpSyms *S = ocp_sym(r.O);
  /* P = ps p, V = vs v: P' = ps v = (ps / vs) V, V' = vs u */
  Sx f[2] = {sx_mulc(S->x[1], ps / vs), sx_mulc(S->u[0], vs)};
  ocp_set_dynamics_explicit(r.O, f);
  ocp_set_lagrange(r.O, sx_sq(S->u[0]), OCP_QUAD_RADAU);
  double x0[2] = {0, 0}, xf[2] = {1 * ps, 0}, xl[2] = {-2 * ps, -2 * vs}, xu[2] = {2 * ps, 2 * vs};
  double ul = -20, uu = 20;
  ocp_bound_x(r.O, xl, xu);
  ocp_bound_x0(r.O, x0, x0);
  ocp_bound_xf(r.O, xf, xf);
  ocp_bound_u(r.O, &ul, &uu);
  ocp_set_time(r.O, 0, 1);
  transcribe_and_solve(&r, 20, 3, 0, NULL, NULL, NULL);
  int it = r.sol.nlp.iter;
  *J = r.sol.obj;
  run_free(&r);
  return it;
}

static void test_ocp_scaling_badly_scaled_twin_same_iterations(void **state) {
  double J1, J2;
  int it1 = scaled_di(1, 1, &J1), it2 = scaled_di(1e3, 1e-3, &J2);
  assert_int_equal(it1, it2);
  assert_true(fabs(J1 - J2) < 1e-8 * J1);
  assert_true(fabs(J1 - 12 / (1 - 1.0 / 400)) < 1e-8);
}

/* A static parameter: x' = p + u, x(0) = 0, x(1) = 2, min int u^2 + (p - 3)^2. With u = c
 * constant, p + c = 2 and the optimum is p = 2.5, J = 0.5; the same with the affine [-0.5, 0.5]
 * parameter scaling of FORMULATION.md 6.6, without scaling, and with bound factors. */
static void test_ocp_parameter_scalings_same_optimum(void **state) {
  for (int variant = 0; variant < 3; variant++) {
    HlError err = {0};
    Run r = {0};
    r.g = sx_graph_new();
    r.O = ocp_new(r.g, 1, 1, 1, 0, NULL, NULL, &err);
    const OcpSyms *S = ocp_sym(r.O);
    Sx f[1] = {sx_add(S->p[0], S->u[0])};
    ocp_set_dynamics_explicit(r.O, f);
    ocp_set_lagrange(r.O, sx_sq(S->u[0]), OCP_QUAD_RADAU);
    ocp_set_mayer(r.O, sx_sq(sx_addc(S->p[0], -3)));
    double x0 = 0, xf = 2, pl = 1, pu = 9;
    ocp_bound_x0(r.O, &x0, &x0);
    ocp_bound_xf(r.O, &xf, &xf);
    ocp_bound_p(r.O, &pl, &pu);
    ocp_set_time(r.O, 0, 1);
    if (variant == 0) ocp_set_param_affine(r.O, 1);
    if (variant == 1) ocp_set_scaling(r.O, 0, NULL, NULL, NULL, 1);
    assert_int_equal(ocp_transcribe(r.O, 8, 3), 0);
    r.z = hl_malloc(sizeof(double) * (size_t)nlp_n(ocp_nlp(r.O)));
    double pg = 7;
    assert_int_equal(ocp_guess(r.O, 0, NULL, NULL, NULL, &pg, r.z), 0);
    if (variant == 0) { /* the parameter variable lives in [-0.5, 0.5] */
      int iv = nlp_n(ocp_nlp(r.O)) - 1;
      assert_true(fabs(nlp_zl(ocp_nlp(r.O))[iv] + 0.5) < 1e-15);
      assert_true(fabs(nlp_zu(ocp_nlp(r.O))[iv] - 0.5) < 1e-15);
      assert_true(fabs(r.z[iv] - 0.25) < 1e-15); /* (7 - 5) / 8 */
    }
    assert_int_equal(ocp_solve(r.O, r.z, &tight_opt, &r.sol), NLP_CONVERGED);
    assert_true(fabs(r.sol.p[0] - 2.5) < 1e-8);
    assert_true(fabs(r.sol.obj - 0.5) < 1e-8);
    run_free(&r);
  }
}

/* ---- time-varying data ------------------------------------------------------------------
 * Tracking r(t) = sin(2t) given as data at the collocation points gives the same optimum as
 * the same reference written symbolically in t. */
static double tracking(int as_data) {
  HlError err = {0};
  Run r = {0};
  r.g = sx_graph_new();
  r.O = ocp_new(r.g, 1, 1, 0, 1, NULL, NULL, &err);
  const OcpSyms *S = ocp_sym(r.O);
  Sx f[1] = {S->u[0]};
  ocp_set_dynamics_explicit(r.O, f);
  Sx ref = as_data ? S->d[0] : sx_sin(sx_mulc(S->t, 2));
  Sx L = sx_add(sx_sq(sx_sub(S->x[0], ref)), sx_mulc(sx_sq(S->u[0]), 1e-2));
  ocp_set_lagrange(r.O, L, OCP_QUAD_RADAU);
  ocp_set_time(r.O, 0.5, 2.5);
  assert_int_equal(ocp_transcribe(r.O, 15, 3), 0);
  for (int i = 0; i < ocp_n_points(r.O); i++) {
    double dv = sin(2 * ocp_point_time(r.O, i));
    assert_int_equal(ocp_set_data(r.O, i, &dv), 0);
  }
  r.z = hl_malloc(sizeof(double) * (size_t)nlp_n(ocp_nlp(r.O)));
  ocp_guess(r.O, 0, NULL, NULL, NULL, NULL, r.z);
  assert_int_equal(ocp_solve(r.O, r.z, &tight_opt, &r.sol), NLP_CONVERGED);
  double J = r.sol.obj;
  assert_true(fabs(r.sol.t[0] - 0.5) < 1e-15 && fabs(r.sol.t[45] - 2.5) < 1e-15);
  run_free(&r);
  return J;
}

static void test_ocp_data_at_points_equals_symbolic_reference(void **state) {
  double J1 = tracking(1), J2 = tracking(0);
  assert_true(J1 > 1e-4);
  if (!(fabs(J1 - J2) < 1e-10)) fail_msg("%.15g vs %.15g", J1, J2);
}

/* ---- input errors ------------------------------------------------------------------------ */
static void test_ocp_rejects_bad_definitions(void **state) {
  HlError err = {0};
  SxGraph *g = sx_graph_new();
  assert_null(ocp_new(g, 0, 1, 0, 0, NULL, NULL, &err));
  assert_non_null(strstr(err.msg, "nx >= 1"));
  OcpProblem *O = ocp_new(g, 1, 1, 0, 0, NULL, NULL, &err);
  assert_true(ocp_transcribe(O, 10, 3) < 0);
  assert_non_null(strstr(ocp_error(O), "no dynamics"));
  const OcpSyms *S = ocp_sym(O);
  Sx f[1] = {S->u[0]};
  ocp_set_dynamics_explicit(O, f);
  assert_true(ocp_transcribe(O, 10, 3) < 0);
  assert_non_null(strstr(ocp_error(O), "no cost"));
  ocp_set_lagrange(O, sx_sq(S->u[0]), OCP_QUAD_RADAU);
  assert_true(ocp_transcribe(O, 10, 7) < 0);
  assert_non_null(strstr(ocp_error(O), "degree 1..5"));
  assert_true(ocp_set_time(O, 1, 0) < 0);
  assert_non_null(strstr(ocp_error(O), "t0 < tf"));
  double lb = 1, ub = 0;
  assert_true(ocp_bound_u(O, &lb, &ub) < 0);
  assert_non_null(strstr(ocp_error(O), "lb > ub"));
  Sx bad = {NULL, SX_NONE};
  assert_true(ocp_add_path(O, 1, &bad, NULL, NULL, NULL, "bad") < 0);
  /* a cost on a symbol that is not a point-function input (x0 belongs to end points) */
  OcpProblem *O2 = ocp_new(g, 1, 1, 0, 0, NULL, NULL, &err);
  const OcpSyms *S2 = ocp_sym(O2);
  Sx f2[1] = {S2->u[0]};
  ocp_set_dynamics_explicit(O2, f2);
  ocp_set_lagrange(O2, sx_mul(S2->x0[0], S2->u[0]), OCP_QUAD_RADAU);
  assert_true(ocp_transcribe(O2, 4, 2) < 0);
  assert_non_null(strstr(ocp_error(O2), "Lagrange"));
  ocp_free(O2);
  assert_int_equal(ocp_transcribe(O, 4, 2), 0);
  double dv = 0;
  assert_true(ocp_set_data(O, 99, &dv) < 0);
  assert_non_null(strstr(ocp_error(O), "out of range"));
  ocp_free(O);
  sx_graph_free(g);
}

/* The assembled NLP of a transcription that uses every feature at once (implicit dynamics,
 * free final time, data, a path constraint on xdot, Radau quadrature, Mayer and boundary
 * terms, parameters, scaling) has gradient, Jacobian and Lagrangian Hessian equal to central
 * differences of its own values. */
static void test_ocp_assembled_derivatives_match_finite_differences(void **state) {
  HlError err = {0};
  SxGraph *g = sx_graph_new();
  OcpProblem *O = ocp_new(g, 2, 1, 1, 1, NULL, NULL, &err);
  const OcpSyms *S = ocp_sym(O);
  const Sx *x = S->x, *xd = S->xdot, *u = S->u, *p = S->p, *d = S->d;
  Sx F[2] = {sx_sub(sx_mul(xd[0], sx_addc(sx_sq(x[1]), 1)), sx_mul(p[0], x[1])),
             sx_sub(xd[1], sx_add(sx_mul(u[0], sx_cos(x[0])), sx_mul(d[0], S->t)))};
  ocp_set_dynamics_implicit(O, F);
  Sx path = sx_add(sx_mul(xd[0], xd[1]), sx_sin(u[0]));
  double pl = -5, pu = 5, ps = 2;
  ocp_add_path(O, 1, &path, &pl, &pu, &ps, "mix");
  ocp_set_lagrange(O, sx_add(sx_sq(sx_sub(x[0], d[0])), sx_mul(sx_sq(u[0]), p[0])), OCP_QUAD_RADAU);
  ocp_set_mayer(O, sx_add(sx_mul(S->tf, S->xf[1]), sx_sq(S->x0[0])));
  Sx e = sx_sub(sx_mul(S->xf[0], S->xf[1]), p[0]);
  ocp_add_boundary(O, 1, &e, NULL, NULL, "end");
  double xl[2] = {-3, -4}, xu[2] = {3, 4}, ul = -2, uu = 2, pl2 = 0.5, pu2 = 3;
  ocp_bound_x(O, xl, xu);
  ocp_bound_u(O, &ul, &uu);
  ocp_bound_p(O, &pl2, &pu2);
  ocp_set_free_time(O, 0.2, 1.5, 0.5, 4);
  ocp_set_param_affine(O, 1); /* offsets in the maps too */
  assert_int_equal(ocp_transcribe(O, 3, 3), 0);
  for (int i = 0; i < ocp_n_points(O); i++) {
    double dv = 0.3 + 0.1 * i;
    ocp_set_data(O, i, &dv);
  }
  NlpProblem *P = ocp_nlp(O);
  int n = nlp_n(P), m = nlp_m(P), nj = nlp_jac_nnz(P), nh = nlp_hess_nnz(P);
  double *z = hl_malloc(sizeof(double) * (size_t)n), *zp = hl_malloc(sizeof(double) * (size_t)n);
  double *grad = hl_malloc(sizeof(double) * (size_t)n), *gp = hl_malloc(sizeof(double) * (size_t)n);
  double *gm = hl_malloc(sizeof(double) * (size_t)n), *col = hl_malloc(sizeof(double) * (size_t)n);
  double *jac = hl_malloc(sizeof(double) * (size_t)nj), *jp = hl_malloc(sizeof(double) * (size_t)nj);
  double *jm = hl_malloc(sizeof(double) * (size_t)nj), *hess = hl_malloc(sizeof(double) * (size_t)nh);
  double *cp = hl_malloc(sizeof(double) * (size_t)m), *cm = hl_malloc(sizeof(double) * (size_t)m);
  double *lam = hl_malloc(sizeof(double) * (size_t)m);
  const int *jr, *jc, *hr, *hc;
  nlp_jac_pattern(P, &jr, &jc);
  nlp_hess_pattern(P, &hr, &hc);
  for (int i = 0; i < n; i++) z[i] = 0.4 * sin(1.3 * i + 0.2);
  for (int r = 0; r < m; r++) lam[r] = cos(0.7 * r);
  double sigma = 0.8, eps = 1e-6;
  assert_int_equal(nlp_eval_grad(P, z, grad), 0);
  assert_int_equal(nlp_eval_jac(P, z, jac), 0);
  assert_int_equal(nlp_eval_hess(P, z, sigma, lam, hess), 0);
  for (int i = 0; i < n; i++) {
    double fp, fm;
    memcpy(zp, z, sizeof(double) * (size_t)n);
    zp[i] = z[i] + eps;
    nlp_eval_f(P, zp, &fp);
    nlp_eval_g(P, zp, cp);
    nlp_eval_grad(P, zp, gp);
    nlp_eval_jac(P, zp, jp);
    zp[i] = z[i] - eps;
    nlp_eval_f(P, zp, &fm);
    nlp_eval_g(P, zp, cm);
    nlp_eval_grad(P, zp, gm);
    nlp_eval_jac(P, zp, jm);
    if (fabs((fp - fm) / (2 * eps) - grad[i]) > 1e-6 * (1 + fabs(grad[i])))
      fail_msg("gradient %d: %g vs %g", i, (fp - fm) / (2 * eps), grad[i]);
    for (int k = 0; k < n; k++) col[k] = sigma * (gp[k] - gm[k]) / (2 * eps);
    for (int a = 0; a < nj; a++) {
      col[jc[a]] += lam[jr[a]] * (jp[a] - jm[a]) / (2 * eps);
      if (jc[a] == i) {
        double fd = (cp[jr[a]] - cm[jr[a]]) / (2 * eps);
        if (fabs(fd - jac[a]) > 1e-6 * (1 + fabs(jac[a])))
          fail_msg("jacobian (%d, %d): %g vs %g", jr[a], i, fd, jac[a]);
      }
    }
    /* Hessian column i: entries (k, i) with k >= i and (i, k) with k < i */
    for (int a = 0; a < nh; a++) {
      int k = hr[a] == i ? hc[a] : hc[a] == i ? hr[a] : -1;
      if (k < 0) continue;
      if (fabs(col[k] - hess[a]) > 1e-5 * (1 + fabs(hess[a])))
        fail_msg("hessian (%d, %d): %g vs %g", k, i, col[k], hess[a]);
      col[k] = 0; /* checked */
    }
    for (int k = 0; k < n; k++)
      if (fabs(col[k]) > 1e-5) fail_msg("hessian (%d, %d) = %g missing from the pattern", k, i, col[k]);
  }
  void *fr[] = {z, zp, grad, gp, gm, col, jac, jp, jm, hess, cp, cm, lam};
  for (size_t i = 0; i < sizeof fr / sizeof fr[0]; i++) hl_free(fr[i]);
  ocp_free(O);
  sx_graph_free(g);
}

/* Allocation k fails, for k = 1, 2, ... until a build succeeds: building a problem, its
 * graph and its transcription fails cleanly with a message, without leaks (ASan). */
static void test_ocp_build_survives_allocation_failures(void **state) {
  int fails = 0, k;
  for (k = 1; k < 20000; k += (k < 400 ? 1 : 13)) {
    hl_alloc_fail_at(k);
    HlError err = {0};
    SxGraph *g = sx_graph_new();
    OcpProblem *O = g ? ocp_new(g, 2, 1, 0, 0, NULL, NULL, &err) : NULL;
    int ok = O != NULL;
    if (ok) {
      const OcpSyms *S = ocp_sym(O);
      Sx f[2] = {S->x[1], S->u[0]};
      ok = ocp_set_dynamics_explicit(O, f) == 0 &&
           ocp_set_lagrange(O, sx_sq(S->u[0]), OCP_QUAD_RADAU) == 0 && ocp_transcribe(O, 3, 2) == 0;
      if (!ok) assert_true(strlen(ocp_error(O)) > 0);
    } else if (g) {
      assert_true(strlen(err.msg) > 0);
    }
    hl_alloc_fail_at(0);
    ocp_free(O);
    sx_graph_free(g);
    if (ok) break;
    fails++;
  }
  assert_true(fails > 50);
  assert_true(k < 20000);
}

/* The NLP sizes and ordering of the transcription (as in bench/OCP.md). */
static void test_ocp_layout_sizes(void **state) {
  HlError err = {0};
  SxGraph *g = sx_graph_new();
  OcpProblem *O = ocp_new(g, 4, 4, 0, 0, NULL, NULL, &err);
  const OcpSyms *S = ocp_sym(O);
  Sx f[4] = {S->x[2], S->x[3], S->u[0], S->u[1]};
  ocp_set_dynamics_explicit(O, f);
  Sx path[2] = {sx_sub(S->u[2], S->u[0]), sx_sub(S->u[3], S->u[1])};
  ocp_add_path(O, 2, path, NULL, NULL, NULL, "id");
  ocp_set_lagrange(O, sx_sq(S->x[0]), OCP_QUAD_MESH);
  assert_int_equal(ocp_transcribe(O, 50, 3), 0);
  NlpProblem *P = ocp_nlp(O);
  /* 4 + 50 * (4 + 3*4 + 4) variables; 50 * (2 + 3*4 + 4) rows */
  assert_int_equal(nlp_n(P), 4 + 50 * 20);
  assert_int_equal(nlp_m(P), 50 * 18);
  char buf[160];
  nlp_describe_row(P, 18 * 7 + 1, buf, sizeof buf);
  assert_string_equal(buf, "constraint 'path' output 'id[1]' at node 7");
  nlp_describe_row(P, 18 * 7 + 2, buf, sizeof buf);
  assert_string_equal(buf, "constraint 'collocation' output 'x0' at node 7");
  nlp_describe_row(P, 18 * 7 + 14, buf, sizeof buf);
  assert_string_equal(buf, "constraint 'continuity' output 'x0' at node 7");
  assert_true(ocp_build_seconds(O) > 0);
  ocp_free(O);
  sx_graph_free(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ocp_double_integrator_exact_discrete_optimum),
      cmocka_unit_test(test_ocp_double_integrator_converges_second_order),
      cmocka_unit_test(test_ocp_bryson_denham_state_bound),
      cmocka_unit_test(test_ocp_brachistochrone_free_final_time),
      cmocka_unit_test(test_ocp_pendulum_swing_up_forward_simulation),
      cmocka_unit_test(test_ocp_scaling_badly_scaled_twin_same_iterations),
      cmocka_unit_test(test_ocp_data_at_points_equals_symbolic_reference),
      cmocka_unit_test(test_ocp_parameter_scalings_same_optimum),
      cmocka_unit_test(test_ocp_rejects_bad_definitions),
      cmocka_unit_test(test_ocp_layout_sizes),
      cmocka_unit_test(test_ocp_assembled_derivatives_match_finite_differences),
      cmocka_unit_test(test_ocp_build_survives_allocation_failures),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
